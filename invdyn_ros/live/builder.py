# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Build a RobotModel from URDF text in a child process: the node never loads the URDF reader.

The URDF reader (yourdfpy, which imports trimesh, scipy and networkx) costs the node ~100 MB
that it never uses once the model exists, and a parse holds the GIL for tens of milliseconds
at a time, which would hold up the torque thread. So :class:`ModelBuilder` runs
``python -m invdyn_ros.live.builder``: the child parses and checks the URDF with
:func:`invdyn_ros.description.urdf.model_from_urdf_string` (every check of
``RobotModel.from_urdf_string``, the same function) and returns the model's constructor
arguments (with ``urdf_dynamics=True`` also the URDF's dynamics tags, read there as well); the
parent builds the RobotModel from them. A refused URDF raises the same exception
with the same message; Python warnings the loader gives are given again in the parent. Answers
are kept in a disk cache (:mod:`invdyn_ros.live.model_cache`), so a node restarted with the same
description starts without a child. When no child can be started (no interpreter on disk) the
build runs in this process instead.
"""
from __future__ import annotations

import os
from pathlib import Path
import pickle
import subprocess
import sys
import threading
from typing import Any, cast, Dict, List, Optional, Set, Tuple, TYPE_CHECKING, Union
import warnings

from invdyn_ros.live import model_cache

if TYPE_CHECKING:
    from invdyn_ros.core.model import RobotModel

BUILD_TIMEOUT = 120.0
"""Seconds a child may take before it is killed and the build refused."""
RELOAD_NICE = 10
"""Niceness of a child that builds while torques flow (a reload): the torque thread, at the
node's own priority, comes first. A prefetched build (at start) runs at the node's priority."""
_PACKAGE_ROOT = str(Path(__file__).resolve().parents[2])
_URDF_PARAMETERS = 'urdf_parameters'
"""Where the child's answer carries the URDF's dynamics tags (``urdf_dynamics=True``)."""
_URDF_SOURCE = 'URDF <dynamics>'

_Key = Tuple[Any, Tuple[Tuple[str, str], ...]]
"""A build's identity: the URDF and its keyword arguments (name, repr of the value)."""
_Answer = Tuple[str, Any, List[Warning]]
"""('ok', constructor kwargs, warnings) or ('error', exception, warnings)."""


class _Arguments:
    """Stands in for RobotModel in the child: keeps the keyword arguments it is built with."""

    def __init__(self, **kwargs: Any) -> None:
        self.kwargs = kwargs


def _key(xml: Any, kwargs: Dict[str, Any]) -> _Key:
    return (xml, tuple(sorted((k, repr(v)) for k, v in kwargs.items())))


class _Cached:
    """A build answered from the disk cache."""

    def __init__(self, kwargs: Dict[str, Any], caught: List[Warning]) -> None:
        self._answer: _Answer = ('ok', kwargs, caught)

    def result(self) -> _Answer:
        """Return ('ok', constructor kwargs, warnings)."""
        return self._answer

    def cancel(self) -> None:
        """Nothing runs."""


class _Build:
    """One child process building one model; :meth:`result` waits for it (and caches it)."""

    def __init__(self, xml: Any, kwargs: Dict[str, Any], nice: int, name: str,
                 proc: Optional[subprocess.Popen[bytes]] = None) -> None:
        self.proc = proc if proc is not None else _spawn()
        self.request = pickle.dumps((xml, kwargs, nice))
        self.name = name
        self._done: Optional[_Answer] = None
        self._lock = threading.Lock()

    def result(self) -> _Answer:
        """Return ('ok', constructor kwargs, warnings) or ('error', exception, warnings)."""
        with self._lock:
            if self._done is None:
                self._done = self._wait()
                if self._done[0] == 'ok':
                    model_cache.store(self.name, self._done[1], self._done[2])
            return self._done

    def _wait(self) -> _Answer:
        try:
            out, err = self.proc.communicate(self.request, timeout=BUILD_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate()
            return 'error', RuntimeError(
                f'the model build took longer than {BUILD_TIMEOUT:g} s and was stopped'), []
        if self.proc.returncode != 0 or not out:
            tail = err.decode('utf-8', 'replace').strip().splitlines()[-3:]
            return 'error', RuntimeError(
                f'the model builder process exited with status {self.proc.returncode}: '
                + ' | '.join(tail)), []
        return cast(_Answer, pickle.loads(out))  # our own child's answer: trusted

    def cancel(self) -> None:
        """Stop the child if it still runs."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def _spawn(*options: str) -> subprocess.Popen[bytes]:
    """Start ``python -m invdyn_ros.live.builder`` with this package first on its path."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [_PACKAGE_ROOT] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    # A session of its own: Ctrl-C in the node's terminal stops the node, which ends this.
    return subprocess.Popen(
        [sys.executable, '-m', 'invdyn_ros.live.builder', *options], stdin=subprocess.PIPE,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, start_new_session=True)


_spare: Optional[subprocess.Popen[bytes]] = None
"""A child that loads the URDF reader before it is given a URDF (see :func:`start_spare`)."""
_spare_lock = threading.Lock()


def start_spare() -> None:
    """
    Start a child that loads the URDF reader now and waits for the first build's request.

    invdyn_node's entry point calls this before it imports rclpy and the kernels: the reader's
    imports (~1 s, mostly trimesh and scipy) then run beside the node's own, and the first
    build, whose URDF the node knows only once its parameters are read, finds them done. The
    first :class:`ModelBuilder` build that needs a child takes it; a first model found in the
    disk cache stops it at once, and so does :func:`drop_spare`. Without a call, nothing changes.
    """
    global _spare
    with _spare_lock:
        if _spare is None:
            try:
                _spare = _spawn('--preload')
            except OSError:
                _spare = None


def _take_spare() -> Optional[subprocess.Popen[bytes]]:
    global _spare
    with _spare_lock:
        proc, _spare = _spare, None
    if proc is not None and proc.poll() is not None:  # it died: a new child is started
        proc.communicate()
        return None
    return proc


def drop_spare() -> None:
    """Stop the spare child if nothing has taken it."""
    proc = _take_spare()
    if proc is not None:
        proc.kill()
        proc.communicate()


_Job = Union[_Cached, _Build]
"""A build that answers :meth:`result` and can be cancelled."""


class ModelBuilder:
    """
    ``RobotModel.from_urdf_string`` in a child process, callable like it.

    :meth:`prefetch` starts a build early (the node does while its kernels load); the next call
    with the same arguments takes that build's result. Other builds run ``nice`` (RELOAD_NICE)
    steps below this process's priority. Thread-safe.
    """

    def __init__(self, nice: int = RELOAD_NICE) -> None:
        self.nice = nice
        self._pending: Optional[Tuple[_Key, _Job]] = None
        self._running: Set[_Job] = set()
        self._lock = threading.Lock()
        self.in_process = False
        """True once starting a child failed: builds then run in this process."""

    def prefetch(self, xml: Any, **kwargs: Any) -> None:
        """Start building the model of ``xml`` now (see :meth:`__call__`)."""
        build = self._start(xml, kwargs, 0)
        if build is not None:
            with self._lock:
                if self._pending is not None:
                    self._pending[1].cancel()
                self._pending = (_key(xml, kwargs), build)

    def __call__(self, xml: Any, **kwargs: Any) -> RobotModel:
        """Return the model of ``xml``; raise what RobotModel.from_urdf_string raises."""
        from invdyn_ros.core.model import RobotModel
        key = _key(xml, kwargs)
        with self._lock:
            pending, self._pending = self._pending, None
        if pending is not None and pending[0] != key:
            pending[1].cancel()
            pending = None
        build = pending[1] if pending is not None else self._start(xml, kwargs, self.nice)
        if build is None:
            return RobotModel.from_urdf_string(xml, **kwargs)
        with self._lock:
            self._running.add(build)
        try:
            status, value, caught = build.result()
        finally:
            with self._lock:
                self._running.discard(build)
        for message in caught:
            warnings.warn(message, stacklevel=2)
        if status == 'error':
            raise value
        urdf = value.get(_URDF_PARAMETERS)
        model = RobotModel(**{k: v for k, v in value.items() if k != _URDF_PARAMETERS})
        if urdf is None:
            return model
        from invdyn_ros.description.parameters import ModelParameters
        return model.with_parameters(ModelParameters.from_dict(urdf, _URDF_SOURCE))

    def close(self) -> None:
        """Stop every child still building (a waiting call then raises RuntimeError)."""
        drop_spare()
        with self._lock:
            pending, self._pending = self._pending, None
            running = list(self._running)
        for build in running + ([pending[1]] if pending is not None else []):
            build.cancel()

    def _start(self, xml: Any, kwargs: Dict[str, Any], nice: int) -> Optional[_Job]:
        if self.in_process:
            return None
        name = model_cache.key(xml, kwargs)
        cached = model_cache.load(name)
        if cached is not None:
            drop_spare()  # the model a spare was started for was cached
            return _Cached(*cached)
        try:
            return _Build(xml, kwargs, nice, name, _take_spare())
        except OSError:
            self.in_process = True
            return None


def _child(argv: List[str]) -> int:
    """
    Read (xml, kwargs, niceness) from stdin, write the pickled answer to stdout.

    ``--preload`` (a spare): load the URDF reader first, then wait for the request.
    """
    out = os.fdopen(os.dup(1), 'wb')
    os.dup2(2, 1)  # anything a library prints goes to stderr, not into the answer
    if '--preload' in argv:
        import invdyn_ros.description.urdf  # noqa: F401
    xml, kwargs, nice = pickle.loads(sys.stdin.buffer.read())
    if nice:
        os.nice(nice)  # before the imports, the build's costliest part
    from invdyn_ros.description.urdf import model_from_urdf_string
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        answer: Tuple[str, Any]
        try:
            urdf_dynamics = kwargs.pop('urdf_dynamics', False)
            answer = ('ok', model_from_urdf_string(_Arguments, xml, **kwargs).kwargs)
            if urdf_dynamics:  # read here too: the node process never parses the URDF
                from invdyn_ros.description.parameters import from_urdf
                answer[1][_URDF_PARAMETERS] = from_urdf(xml).to_dict()
        except Exception as err:  # noqa: B902 - handed to the parent, which raises it
            answer = ('error', err)
    found = [w.message for w in caught]
    try:
        data = pickle.dumps(answer + (found,))
    except Exception as err:  # noqa: B902 - an exception or warning pickle cannot carry
        data = pickle.dumps(('error', RuntimeError(f'{type(answer[1]).__name__}: '
                                                   f'{answer[1]}; ({err})'), []))
    out.write(data)
    out.close()
    return 0


if __name__ == '__main__':
    sys.exit(_child(sys.argv[1:]))
