# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
A disk cache of parsed URDFs, so that a node restarted with the same description skips the parse.

An entry is what the builder's child answered for one URDF text and one set of loader arguments:
the RobotModel's constructor arguments and the loader's Python warnings, as JSON (floats written
by repr, so read back bit for bit; no pickle, so an entry can only ever be data). The key hashes
the text, the arguments, the source of every module the parse runs and the versions of yourdfpy
and numpy: any change there is a different key, never a stale entry. A refused URDF is not
cached. The directory is ``$INVDYN_MODEL_CACHE`` (empty: no cache), else
``$XDG_CACHE_HOME/invdyn_ros/models`` (``~/.cache/...``); at most MAX_ENTRIES are kept. Any
problem reading or writing an entry only means a cache miss.
"""
from __future__ import annotations

import hashlib
import importlib
import json
import os
from pathlib import Path
import tempfile
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

ENV = 'INVDYN_MODEL_CACHE'
MAX_ENTRIES = 64
_PACKAGE = Path(__file__).resolve().parents[1]
_SOURCES = ('errors.py', 'core/inertia.py', 'core/spatial.py', 'description/urdf.py',
            'description/xmlsafe.py', 'description/__init__.py', 'description/parameters.py',
            'live/builder.py', 'live/model_cache.py')
_CATEGORIES = ('builtins', 'invdyn_ros.errors')
"""Modules a cached warning's category may come from."""
_code_digest: Optional[str] = None


def directory() -> Optional[Path]:
    """Return the cache directory, or None when caching is off."""
    env = os.environ.get(ENV)
    if env is not None:
        return Path(env) if env else None
    base = os.environ.get('XDG_CACHE_HOME') or str(Path.home() / '.cache')
    return Path(base) / 'invdyn_ros' / 'models'


def _code() -> str:
    global _code_digest
    if _code_digest is None:
        from importlib.metadata import PackageNotFoundError, version
        h = hashlib.sha256()
        for rel in _SOURCES:
            path = _PACKAGE / rel
            h.update(rel.encode() + b'\0' + (path.read_bytes() if path.exists() else b''))
        try:
            h.update(version('yourdfpy').encode())
        except PackageNotFoundError:
            h.update(b'no yourdfpy')
        h.update(np.__version__.encode())
        _code_digest = h.hexdigest()
    return _code_digest


def key(xml: Any, kwargs: Dict[str, Any]) -> str:
    """Return the cache key of one build."""
    h = hashlib.sha256(_code().encode())
    h.update(b'bytes\0' + xml if isinstance(xml, bytes) else b'str\0' + str(xml).encode())
    h.update(repr(sorted((k, np.asarray(v).tolist() if k == 'gravity' else v)
                         for k, v in kwargs.items())).encode())
    return h.hexdigest()


def _plain(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return {'array': x.tolist(), 'dtype': x.dtype.str}
    if isinstance(x, tuple):
        return {'tuple': [_plain(v) for v in x]}
    if isinstance(x, list):
        return [_plain(v) for v in x]
    if isinstance(x, dict):
        return {'dict': [[k, _plain(v)] for k, v in x.items()]}
    if isinstance(x, np.generic):
        return x.item()
    return x


def _value(x: Any) -> Any:
    if isinstance(x, list):
        return [_value(v) for v in x]
    if isinstance(x, dict):
        if 'array' in x:
            return np.array(x['array'], dtype=np.dtype(x['dtype']))
        if 'tuple' in x:
            return tuple(_value(v) for v in x['tuple'])
        return {k: _value(v) for k, v in x['dict']}
    return x


def load(name: str) -> Optional[Tuple[Dict[str, Any], List[Warning]]]:
    """Return (constructor kwargs, warnings) cached under ``name``, or None."""
    folder = directory()
    if folder is None:
        return None
    try:
        data = json.loads((folder / f'{name}.json').read_text())
        found = []
        for module, category, text in data['warnings']:
            cls = getattr(importlib.import_module(module), category) \
                if module in _CATEGORIES else UserWarning
            found.append(cls(text) if isinstance(cls, type) and issubclass(cls, Warning)
                         else UserWarning(text))
        return {k: _value(v) for k, v in data['kwargs'].items()}, found
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def store(name: str, kwargs: Dict[str, Any], caught: List[Warning]) -> None:
    """Cache one successful build's answer under ``name`` (silently skipped on any problem)."""
    folder = directory()
    if folder is None:
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        text = json.dumps({'kwargs': {k: _plain(v) for k, v in kwargs.items()},
                           'warnings': [[type(w).__module__, type(w).__qualname__, str(w)]
                                        for w in caught]})
        fd, tmp = tempfile.mkstemp(dir=folder, suffix='.tmp')
        with os.fdopen(fd, 'w') as f:
            f.write(text)
        os.replace(tmp, folder / f'{name}.json')
        entries = sorted(folder.glob('*.json'), key=lambda p: p.stat().st_mtime)
        for old in entries[:-MAX_ENTRIES]:
            old.unlink()
    except (OSError, TypeError, ValueError):
        pass
