# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The few C functions of rcl, rcutils and libc that the native joint-state path calls (ctypes).

They are the libraries rclpy itself runs on, found through rclpy's extension module (the
libraries it was linked with): nothing is built or downloaded. :func:`bind` answers
:class:`Rcl` (function addresses for the compiled callback, callables for Python) or raises
:class:`Unavailable` saying what is missing; the node then runs the Python path. The
structures are those of rcutils (``rcutils_uint8_array_t``, which is
``rcl_serialized_message_t``, and ``rcutils_allocator_t``), stable since ROS 2 Dashing.
"""
from __future__ import annotations

import ctypes
import os
from typing import Optional

__all__ = ['MessageInfo', 'Rcl', 'SerializedMessage', 'Unavailable', 'bind']


class Unavailable(RuntimeError):
    """This process cannot run the native path; the message says why."""


class Allocator(ctypes.Structure):
    """rcutils_allocator_t: allocate, deallocate, reallocate, zero_allocate, state."""

    _fields_ = [(name, ctypes.c_void_p)
                for name in ('allocate', 'deallocate', 'reallocate', 'zero_allocate', 'state')]


class SerializedMessage(ctypes.Structure):
    """rcutils_uint8_array_t (rcl_serialized_message_t): one message's CDR bytes."""

    _fields_ = [('buffer', ctypes.c_void_p), ('buffer_length', ctypes.c_size_t),
                ('buffer_capacity', ctypes.c_size_t), ('allocator', Allocator)]


class Gid(ctypes.Structure):
    """rmw_gid_t since Iron: the implementation's name and RMW_GID_STORAGE_SIZE (16) bytes."""

    _fields_ = [('implementation_identifier', ctypes.c_char_p), ('data', ctypes.c_uint8 * 16)]


class MessageInfo(ctypes.Structure):
    """rmw_message_info_t: what rmw says of a taken message (times in ns of rmw's clock)."""

    _fields_ = [('source_timestamp', ctypes.c_int64), ('received_timestamp', ctypes.c_int64),
                ('publication_sequence_number', ctypes.c_uint64),
                ('reception_sequence_number', ctypes.c_uint64), ('publisher_gid', Gid),
                ('from_intra_process', ctypes.c_bool)]


RECEIVED_OFFSET = MessageInfo.received_timestamp.offset
"""Byte offset of received_timestamp in rmw_message_info_t (the compiled callback reads it)."""


def _rclpy_libraries() -> ctypes.CDLL:
    """
    Return rclpy's own extension module, through which its rcl and rcutils resolve.

    dlsym on a library's handle searches the libraries it was linked with, so the functions
    found are those rclpy itself calls, whatever their files are named or wherever they lie.
    """
    try:
        from rclpy.impl.implementation_singleton import rclpy_implementation
    except ImportError as err:
        raise Unavailable(f'rclpy cannot be imported: {err}') from None
    path = getattr(rclpy_implementation, '__file__', None)
    if not path:
        raise Unavailable("rclpy's extension module has no file")
    try:
        # Loaded already by the import above: RTLD_NOLOAD hands back that same copy.
        return ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
    except OSError as err:
        raise Unavailable(f"rclpy's extension module is not loaded: {err}") from None


def _address(function) -> int:
    return int(ctypes.cast(function, ctypes.c_void_p).value or 0)


class Rcl:
    """The bound functions: ``addr`` for the compiled callback, Python callables for the rest."""

    def __init__(self) -> None:
        linked = _rclpy_libraries()
        libc = ctypes.CDLL(None)
        try:
            self.addr = {
                'take': _address(linked.rcl_take_serialized_message),
                'publish': _address(linked.rcl_publish_serialized_message),
                'trylock': _address(libc.pthread_mutex_trylock),
                'unlock': _address(libc.pthread_mutex_unlock),
                'clock': _address(libc.clock_gettime),
                'memcpy': _address(libc.memcpy),
                'notify': _address(libc.eventfd_write),
            }
            self._set_callback = linked.rcl_subscription_set_on_new_message_callback
            self._array_init = linked.rcutils_uint8_array_init
            self._array_fini = linked.rcutils_uint8_array_fini
            self._default_allocator = linked.rcutils_get_default_allocator
        except AttributeError as err:
            raise Unavailable(f'the rcl C API lacks a function: {err}') from None
        self._set_callback.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        self._set_callback.restype = ctypes.c_int32
        self._array_init.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        self._array_init.restype = ctypes.c_int32
        self._array_fini.argtypes = [ctypes.c_void_p]
        self._array_fini.restype = ctypes.c_int32
        self._default_allocator.restype = Allocator
        self._default_allocator.argtypes = []
        # Python's side of the mutex the compiled callback holds; ctypes releases the GIL
        # while it waits, so the callback (which never needs the GIL) cannot deadlock with it.
        self.mutex_lock = libc.pthread_mutex_lock
        self.mutex_unlock = libc.pthread_mutex_unlock
        for f in (self.mutex_lock, self.mutex_unlock):
            f.argtypes, f.restype = [ctypes.c_void_p], ctypes.c_int

    def set_callback(self, subscription: int, callback: Optional[int], user_data: int) -> None:
        """Set (or with None clear) rcl's on-new-message callback of ``subscription``."""
        ret = self._set_callback(subscription, callback, user_data if callback else None)
        if ret != 0:
            raise Unavailable(f'rcl_subscription_set_on_new_message_callback failed ({ret}): '
                              'this RMW has no message callbacks')

    def serialized(self, message: SerializedMessage, capacity: int) -> None:
        """Initialise ``message`` with ``capacity`` bytes from rcutils' allocator."""
        allocator = self._default_allocator()
        if self._array_init(ctypes.addressof(message), capacity, ctypes.byref(allocator)) != 0:
            raise MemoryError(f'rcutils_uint8_array_init({capacity}) failed')

    def release(self, message: SerializedMessage) -> None:
        """Free what :meth:`serialized` (or a take that grew it) allocated."""
        if message.buffer:
            self._array_fini(ctypes.addressof(message))

    def borrowed(self, message: SerializedMessage, address: int, size: int) -> None:
        """Point ``message`` at ``size`` bytes owned elsewhere (a message to publish)."""
        message.buffer, message.buffer_length, message.buffer_capacity = address, size, size
        message.allocator = self._default_allocator()


_bound: Optional[Rcl] = None


def bind() -> Rcl:
    """Return the process's :class:`Rcl` (bound once), or raise :class:`Unavailable`."""
    global _bound
    if _bound is None:
        _bound = Rcl()
    return _bound
