# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
ROS 2 CDR (XCDR1, plain) of the node's messages, read and written without rclpy or rosbags.

Reading walks one message with every length and count checked against the buffer, so that
malformed bytes raise :class:`CdrError` (a truncated buffer, a length field past the end, a
string without its NUL or not UTF-8, an unknown encapsulation) and nothing is read past the end.
The walk also records the message's *structural* byte spans (encapsulation, string lengths and
contents, sequence counts): two messages of one length whose structural bytes are equal have
their numbers at the same offsets, so a layout found once is reused by comparing a few byte
slices (:meth:`Layout.matches`) and the numbers are read with numpy. The bag reader uses the same
layouts to decode a topic's messages in bulk. Writing builds a message once (:class:`Template`)
so that each answer only overwrites its stamp and numbers. Offsets are bytes from the start of
the buffer; CDR aligns each value to its size counted from the end of the 4-byte encapsulation.
"""
from __future__ import annotations

import struct
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

ENCAPSULATIONS = {b'\x00\x00': '>', b'\x00\x01': '<'}
"""Plain CDR big and little endian, as struct byte orders (what rmw implementations send)."""
JOINT_FIELDS = ('position', 'velocity', 'effort')
HEADER = 4
"""Bytes of the encapsulation header; alignment counts from its end."""
STAMP = slice(4, 12)
"""A std_msgs/Header's stamp (sec int32, nanosec uint32) is the first field of each message."""

Span = Tuple[int, int]


class CdrError(ValueError):
    """Bytes that are not a well-formed message of the expected type; says where and why."""


# The functional form: a field named ``count`` shadows tuple.count, which mypy refuses in the
# class form (the field is what callers read; nobody counts items of an Array).
Array = NamedTuple('Array', [('offset', int), ('count', int)])
Array.__doc__ = """A float64[] field: offset of its first value and its length."""


class _Walker:
    """One pass over a CDR buffer, bounds-checked, recording its structural spans."""

    def __init__(self, buf: bytes, what: str) -> None:
        self.buf, self.what, self.size = buf, what, len(buf)
        order = ENCAPSULATIONS.get(bytes(buf[:2]))
        if order is None:
            if self.size < HEADER:
                raise CdrError(f'{what}: {self.size} bytes, shorter than the CDR header')
            raise CdrError(f'{what}: encapsulation 0x{bytes(buf[:2]).hex()} is not plain CDR')
        self.order = order
        self._u32 = struct.Struct(order + 'I')
        self.spans: List[Span] = []
        self.offset = self._unpadded = 0
        self._take(HEADER, 'the encapsulation header', structural=True)

    def _align(self, size: int) -> None:
        self._unpadded = self.offset
        self.offset += (-(self.offset - HEADER)) % size

    def _take(self, size: int, field: str, structural: bool = False) -> int:
        start = self.offset
        if start + size > self.size:
            raise CdrError(f'{self.what}: {field} needs bytes {start} to {start + size}, the '
                           f'message has {self.size} (truncated, or a length field too large)')
        self.offset = start + size
        if structural:
            # Spans separated only by alignment padding become one (fewer compares per message;
            # padding that differs only costs a fresh walk).
            if self.spans and self.spans[-1][1] in (start, self._unpadded):
                self.spans[-1] = (self.spans[-1][0], self.offset)
            else:
                self.spans.append((start, self.offset))
        self._unpadded = self.offset
        return start

    def skip(self, size: int, align: int, field: str) -> int:
        """Pass over ``size`` bytes of numbers aligned to ``align``; return their offset."""
        self._align(align)
        return self._take(size, field)

    def count(self, field: str) -> int:
        """Read a sequence length or string length (uint32)."""
        self._align(4)
        n: int = self._u32.unpack_from(self.buf, self._take(4, f'the length of {field}', True))[0]
        return n

    def string(self, field: str) -> str:
        """Read a string: its length (with the NUL), its UTF-8 bytes, the NUL."""
        length = self.count(field)
        start = self._take(length, field, structural=True)
        if length == 0:  # some writers send "" as length 0; rmw sends 1 and the NUL
            return ''
        if self.buf[start + length - 1] != 0:
            raise CdrError(f'{self.what}: {field} does not end with a NUL byte')
        try:
            return bytes(self.buf[start:start + length - 1]).decode('utf-8')
        except UnicodeDecodeError as err:
            raise CdrError(f'{self.what}: {field} is not UTF-8 ({err.reason} at byte '
                           f'{err.start})') from None

    def strings(self, field: str) -> Tuple[str, ...]:
        """Read a string[]; its length is checked against the bytes left before the walk."""
        n = self.count(field)
        if 4 * n > self.size - self.offset:  # each string takes 4 bytes at least
            raise CdrError(f'{self.what}: {field} claims {n} strings, more than the '
                           f'{self.size - self.offset} bytes left can hold')
        return tuple(self.string(f'{field}[{i}]') for i in range(n))

    def doubles(self, field: str) -> Array:
        """Pass over a float64[]; return where its values are."""
        n = self.count(field)
        if n == 0:
            return Array(self.offset, 0)
        return Array(self.skip(8 * n, 8, f'{field} ({n} values)'), n)


class Layout(NamedTuple):
    """Where one message's numbers are, valid for every message with the same structure."""

    size: int
    spans: Tuple[Tuple[int, int, bytes], ...]
    order: str
    """The message's byte order: '<' little or '>' big endian."""
    dtype: np.dtype
    """float64 in that byte order."""

    def matches(self, buf: bytes) -> bool:
        """Return True if ``buf`` has this length and these structural bytes."""
        if len(buf) != self.size:
            return False
        for start, end, value in self.spans:
            if buf[start:end] != value:
                return False
        return True


def _layout(walker: _Walker) -> Layout:
    return Layout(walker.size, tuple((a, b, bytes(walker.buf[a:b])) for a, b in walker.spans),
                  walker.order, np.dtype(walker.order + 'f8'))


def _header(w: _Walker) -> str:
    w.skip(8, 4, 'header.stamp')
    return w.string('header.frame_id')


class JointStateLayout(NamedTuple):
    """A sensor_msgs/JointState's names and where its three arrays are."""

    layout: Layout
    frame_id: str
    names: Tuple[str, ...]
    arrays: Dict[str, Array]
    """position, velocity, effort."""


def joint_state(buf: bytes) -> JointStateLayout:
    """Walk a sensor_msgs/JointState; raise CdrError if it is malformed."""
    w = _Walker(buf, 'JointState')
    frame = _header(w)
    names = w.strings('name')
    arrays = {field: w.doubles(field) for field in JOINT_FIELDS}
    return JointStateLayout(_layout(w), frame, names, arrays)


class TrajectoryLayout(NamedTuple):
    """A trajectory_msgs/JointTrajectory's joint names and where each point's numbers are."""

    layout: Layout
    names: Tuple[str, ...]
    points: int
    accelerations: Optional[Array]
    """points[0].accelerations; None without points."""
    fields: Tuple[Tuple[Array, Array, Array], ...] = ()
    """Per point: its positions, velocities and accelerations."""
    times: Tuple[int, ...] = ()
    """Per point: the offset of time_from_start (sec int32, nanosec uint32)."""


def joint_trajectory(buf: bytes) -> TrajectoryLayout:
    """Walk a trajectory_msgs/JointTrajectory (every point); raise CdrError if malformed."""
    w = _Walker(buf, 'JointTrajectory')
    _header(w)
    names = w.strings('joint_names')
    points = w.count('points')
    if 24 * points > w.size - w.offset:  # 4 empty arrays and time_from_start: 24 bytes at least
        raise CdrError(f'JointTrajectory: points claims {points} points, more than the '
                       f'{w.size - w.offset} bytes left can hold')
    fields: List[Tuple[Array, Array, Array]] = []
    times: List[int] = []
    for k in range(points):
        p, v, a = (w.doubles(f'points[{k}].{field}')
                   for field in ('positions', 'velocities', 'accelerations'))
        w.doubles(f'points[{k}].effort')
        times.append(w.skip(8, 4, f'points[{k}].time_from_start'))
        fields.append((p, v, a))
    first = fields[0][2] if fields else None
    return TrajectoryLayout(_layout(w), names, points, first, tuple(fields), tuple(times))


def point_values(buf: bytes, layout: Layout, arrays: Sequence[Array]) -> np.ndarray:
    """Return the (K, m) doubles of K equally long arrays of ``buf`` (one field of K points)."""
    m = arrays[0].count
    out = np.empty((len(arrays), m))
    for k, arr in enumerate(arrays):
        out[k] = np.frombuffer(buf, layout.dtype, m, arr.offset)
    return out


def durations(buf: bytes, layout: Layout, offsets: Sequence[int]) -> np.ndarray:
    """Return the builtin_interfaces/Duration at each offset of ``buf`` as seconds (K,)."""
    pair = struct.Struct(layout.order + 'iI')
    pairs = (pair.unpack_from(buf, o) for o in offsets)
    return np.array([sec + nsec * 1e-9 for sec, nsec in pairs])


class WrenchLayout(NamedTuple):
    """A geometry_msgs/WrenchStamped's frame and where its 6 doubles (force, torque) are."""

    layout: Layout
    frame_id: str
    offset: int


def wrench_stamped(buf: bytes) -> WrenchLayout:
    """Walk a geometry_msgs/WrenchStamped; raise CdrError if it is malformed."""
    w = _Walker(buf, 'WrenchStamped')
    frame = _header(w)
    offset = w.skip(48, 8, 'wrench (force, torque)')
    return WrenchLayout(_layout(w), frame, offset)


def stamp(buf: bytes, layout: Layout) -> bytes:
    """Return the 8 header stamp bytes of ``buf`` little-endian (as the templates write them)."""
    if layout.order == '<':
        return buf[STAMP]
    return struct.pack('<iI', *struct.unpack_from('>iI', buf, 4))


# ------------------------------------------------------------------ writing
class _Writer:
    """Little-endian CDR written field by field (the layout rmw implementations produce)."""

    def __init__(self) -> None:
        self.buf = bytearray(b'\x00\x01\x00\x00')

    def align(self, size: int) -> None:
        self.buf += bytes((-(len(self.buf) - HEADER)) % size)

    def u32(self, value: int) -> None:
        self.align(4)
        self.buf += struct.pack('<I', value)

    def string(self, text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        self.u32(len(data))
        self.buf += data

    def doubles(self, n: int) -> int:
        self.u32(n)
        if n == 0:
            return len(self.buf)
        self.align(8)
        self.buf += bytes(8 * n)
        return len(self.buf) - 8 * n

    def header(self) -> None:
        self.buf += bytes(8)  # the stamp, written per message
        self.string('')


class Template:
    """
    One message's CDR bytes, built once; per message only its stamp and values are written.

    ``values`` is a writeable float64 view (n,) into the bytes, written with numpy
    (``np.take(..., out=values)``); :meth:`message` then returns the bytes to publish.
    """

    def __init__(self, buf: bytearray, offset: int, n: int, stamped: bool) -> None:
        self.buf = buf
        self.offset = offset
        """Byte offset of the first value."""
        self.values = np.frombuffer(buf, dtype='<f8', count=n, offset=offset)
        self.stamped = stamped

    def message(self, stamp: bytes = b'') -> bytes:
        """Return the message, with ``stamp`` (8 bytes from :func:`stamp`) if it has a header."""
        if self.stamped:
            self.buf[STAMP] = stamp
        return bytes(self.buf)


def joint_state_template(names: Sequence[str]) -> Template:
    """Return a sensor_msgs/JointState with ``names`` and ``effort`` (position, velocity [])."""
    w = _Writer()
    w.header()
    w.u32(len(names))
    for name in names:
        w.string(name)
    w.doubles(0)
    w.doubles(0)
    offset = w.doubles(len(names))
    return Template(w.buf, offset, len(names), stamped=True)


class StateTemplate:
    """
    A sensor_msgs/JointState of fixed names, all three arrays of n values, built once.

    ``position``, ``velocity`` and ``effort`` are writeable float64 views (n,) into the bytes;
    :meth:`message` writes the stamp and returns the bytes to publish (a joint-state driver's
    message, as the simulation sends it).
    """

    def __init__(self, names: Sequence[str]) -> None:
        """Lay out the message for ``names``."""
        w = _Writer()
        w.header()
        w.u32(len(names))
        for name in names:
            w.string(name)
        n = len(names)
        offsets = [w.doubles(n) for _ in JOINT_FIELDS]
        self.buf = w.buf
        self.position, self.velocity, self.effort = (
            np.frombuffer(self.buf, dtype='<f8', count=n, offset=off) for off in offsets)

    def message(self, stamp_ns: int) -> bytes:
        """Return the message stamped ``stamp_ns`` [ns]."""
        self.buf[STAMP] = struct.pack('<iI', stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)
        return bytes(self.buf)


def float64_multiarray_template(n: int, label: str) -> Template:
    """Return a std_msgs/Float64MultiArray of ``n`` values with one dimension ``label``."""
    w = _Writer()
    w.u32(1)  # layout.dim: one MultiArrayDimension
    w.string(label)
    w.u32(n)  # size
    w.u32(n)  # stride
    w.u32(0)  # layout.data_offset
    offset = w.doubles(n)
    return Template(w.buf, offset, n, stamped=False)


def wrench_stamped_template(frame_id: str) -> Template:
    """Return a geometry_msgs/WrenchStamped in ``frame_id``; values = (force, torque) (6,)."""
    w = _Writer()
    w.buf += bytes(8)  # the stamp, written per message
    w.string(frame_id)
    w.align(8)
    offset = len(w.buf)
    w.buf += bytes(48)
    return Template(w.buf, offset, 6, stamped=True)
