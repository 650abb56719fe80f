# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Read a file that a parameter or a command line names, as untrusted input.

Any participant of the ROS graph may set a node's parameters, so a path one names is read with
bounds: a regular file only (no device, FIFO or socket is ever opened; nothing under /proc or
/sys, whose files claim sizes they do not have), at most :data:`MAX_BYTES` (checked before
opening, on the opened file, and counted while reading), opened without blocking and without
following a link swapped in after the check, and where directories are given, only inside one
of them (symbolic links resolved first). Errors name the path and the rule broken, never
anything the file holds. A kernel file system mounted elsewhere is not recognised by its path;
the cap still bounds what is read, and the content check refuses it without quoting it.
"""
from __future__ import annotations

import os
from pathlib import Path
import stat
from typing import List, Sequence, Union

from invdyn_ros.errors import ParametersError

MAX_BYTES = 1 << 20
"""Largest file read [bytes]: 1 MiB, some thousand times a 7-DoF arm's parameters file."""
PSEUDO_FILESYSTEMS = (Path('/proc'), Path('/sys'))
"""Kernel file systems: their 'regular files' are generated on read, of any length."""


def read_bounded(path: Union[str, Path], allowed_dirs: Sequence[Union[str, Path]] = (),
                 max_bytes: int = MAX_BYTES) -> bytes:
    """
    Return the bytes of the regular file ``path``; raise ParametersError naming the rule broken.

    ``allowed_dirs`` (empty: any directory) are where the file, its links resolved, must lie.
    Nothing but a regular file is ever opened (opening a device can act: reset a board, arm a
    watchdog); the file opened is checked to be the one inspected (no link swapped in between).
    """
    where = str(path)
    try:
        real = Path(os.path.realpath(path))
    except (OSError, ValueError) as err:
        raise ParametersError(f'{where}: cannot resolve the path ({type(err).__name__})') from None
    _check_place(where, real, allowed_dirs)
    try:
        seen = os.stat(real, follow_symlinks=False)
    except OSError as err:
        raise ParametersError(f'{where}: cannot read: {err.strerror}') from None
    _check_file(where, seen, max_bytes)
    try:
        fd = os.open(real, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC
                     | os.O_NOFOLLOW)
    except OSError as err:
        raise ParametersError(f'{where}: cannot read: {err.strerror}') from None
    try:
        info = os.fstat(fd)
        _check_file(where, info, max_bytes)
        opened = Path(os.readlink(f'/proc/self/fd/{fd}'))
        if (info.st_dev, info.st_ino) != (seen.st_dev, seen.st_ino) or opened != real:
            raise ParametersError(f'{where}: refused: it changed while it was opened')
        chunks: List[bytes] = []
        size = 0
        while True:
            chunk = os.read(fd, max_bytes + 1 - size)
            if not chunk:
                return b''.join(chunks)
            chunks.append(chunk)
            size += len(chunk)
            if size > max_bytes:
                raise ParametersError(f'{where}: refused: it grew past the {max_bytes} bytes '
                                      'read at most while it was read')
    except OSError as err:
        raise ParametersError(f'{where}: cannot read: {err.strerror}') from None
    finally:
        os.close(fd)


def _check_place(where: str, real: Path, allowed_dirs: Sequence[Union[str, Path]]) -> None:
    """Refuse a resolved path under a kernel file system or outside ``allowed_dirs``."""
    if any(real == fs or fs in real.parents for fs in PSEUDO_FILESYSTEMS):
        raise ParametersError(f'{where}: refused: a kernel pseudo-file ({real.parts[1]})')
    if allowed_dirs:
        dirs = [Path(os.path.realpath(d)) for d in allowed_dirs]
        if not any(d in real.parents for d in dirs):
            raise ParametersError(f'{where}: refused: not inside an allowed directory '
                                  f'({", ".join(map(str, dirs))})')


def _check_file(where: str, info: os.stat_result, max_bytes: int) -> None:
    """Refuse anything but a regular file of at most ``max_bytes``."""
    if not stat.S_ISREG(info.st_mode):
        raise ParametersError(f'{where}: refused: not a regular file ({_kind(info.st_mode)})')
    if info.st_size > max_bytes:
        raise ParametersError(f'{where}: refused: {info.st_size} bytes, more than the '
                              f'{max_bytes} read at most')


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, 'a directory'), (stat.S_ISCHR, 'a character device'),
                       (stat.S_ISBLK, 'a block device'), (stat.S_ISFIFO, 'a FIFO'),
                       (stat.S_ISSOCK, 'a socket')):
        if test(mode):
            return name
    return 'not a regular file'


__all__ = ['MAX_BYTES', 'read_bounded']
