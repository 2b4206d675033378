"""Which publisher sent each message of a subscription (rmw_message_info_t.publisher_gid), under rclpy 7.

rclpy's MessageInfo carries ``publisher_gid`` only from the release after Jazzy (ros2/rclpy#1466); Jazzy's
rclpy 7 takes it from rcl and drops it, handing a message-info callback only the timestamps and sequence
numbers. :class:`PublisherAwareExecutor` therefore takes the messages of the subscriptions marked with
:func:`mark` itself: ``rcl_take_serialized_message`` (the rcl call rclpy makes, keeping the message info),
``rclpy.serialization.deserialize_message``, and the callback gets ``(message, info)`` with
``info["publisher_gid"]`` (16 bytes, the publisher's ``endpoint_gid`` in the graph). Every other
subscription is taken by rclpy as always.

The C layout read is Jazzy's (rmw 7, ``RMW_GID_STORAGE_SIZE`` 16) and is checked on every take: the gid's
implementation identifier must be the running rmw's. Where librcl cannot be loaded, or the check fails
once, it falls back to rclpy's own take for good (``available`` false, ``problem`` says why): the callback's
info then has no ``publisher_gid``, and the caller must cope without (the driver then refuses commands it
cannot attribute while more than one publisher is matched). An rclpy that does pass ``publisher_gid`` needs
none of this: its own take is used and the key is already there.
"""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path
from typing import Any

from rclpy.exceptions import InvalidHandle
from rclpy.executors import SingleThreadedExecutor, await_or_execute
from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription
from rclpy.utilities import get_rmw_implementation_identifier

GID_SIZE = 16  # RMW_GID_STORAGE_SIZE of rmw 7 (Jazzy)
RCL_RET_OK = 0
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401  # nothing to take
_MARK = "_wrist_publisher_gid_take"


class _Allocator(ctypes.Structure):
    _fields_ = [
        ("allocate", ctypes.c_void_p),
        ("deallocate", ctypes.c_void_p),
        ("reallocate", ctypes.c_void_p),
        ("zero_allocate", ctypes.c_void_p),
        ("state", ctypes.c_void_p),
    ]


class _Uint8Array(ctypes.Structure):  # rcutils_uint8_array_t = rmw_serialized_message_t
    _fields_ = [
        ("buffer", ctypes.POINTER(ctypes.c_uint8)),
        ("buffer_length", ctypes.c_size_t),
        ("buffer_capacity", ctypes.c_size_t),
        ("allocator", _Allocator),
    ]


class _Gid(ctypes.Structure):
    _fields_ = [("implementation_identifier", ctypes.c_char_p), ("data", ctypes.c_uint8 * GID_SIZE)]


class _MessageInfo(ctypes.Structure):
    _fields_ = [
        ("source_timestamp", ctypes.c_int64),
        ("received_timestamp", ctypes.c_int64),
        ("publication_sequence_number", ctypes.c_uint64),
        ("reception_sequence_number", ctypes.c_uint64),
        ("publisher_gid", _Gid),
        ("from_intra_process", ctypes.c_bool),
    ]


def _loaded_library(stem: str) -> ctypes.CDLL:
    """The shared library already mapped into this process by rclpy (the same copy, not a second one)."""
    try:
        maps = Path("/proc/self/maps").read_text().splitlines()
    except OSError:
        maps = []
    for line in maps:
        path = line.split()[-1] if line.split() else ""
        if Path(path).name.startswith(f"{stem}.so"):
            return ctypes.CDLL(path)
    return ctypes.CDLL(f"{stem}.so")


class _Taker:
    """rcl_take_serialized_message with the message info, on one reusable buffer per subscription."""

    def __init__(self) -> None:
        self.problem = ""
        self.available = False
        self._lock = threading.Lock()
        try:
            self._rcl = _loaded_library("librcl")
            self._rcutils = _loaded_library("librcutils")
            self._take = self._rcl.rcl_take_serialized_message
            self._take.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Uint8Array), ctypes.POINTER(_MessageInfo),
                                   ctypes.c_void_p]  # fmt: skip
            self._take.restype = ctypes.c_int32
            self._default_allocator = self._rcutils.rcutils_get_default_allocator
            self._default_allocator.restype = _Allocator
            self._init = self._rcutils.rcutils_uint8_array_init
            self._init.argtypes = [ctypes.POINTER(_Uint8Array), ctypes.c_size_t, ctypes.POINTER(_Allocator)]
            self._init.restype = ctypes.c_int32
            self._reset_error = self._rcutils.rcutils_reset_error
            self._identifier = get_rmw_implementation_identifier()
        except (OSError, AttributeError) as error:
            self.problem = f"librcl's rcl_take_serialized_message is not reachable: {error}"
            return
        self.available = True
        self._buffers: dict[int, _Uint8Array] = {}

    def _buffer(self, pointer: int) -> _Uint8Array:
        buffer = self._buffers.get(pointer)
        if buffer is None:
            buffer = _Uint8Array()
            allocator = self._default_allocator()
            if self._init(ctypes.byref(buffer), 1024, ctypes.byref(allocator)) != RCL_RET_OK:
                self._reset_error()
                raise MemoryError("rcutils_uint8_array_init failed for the serialized-message buffer")
            self._buffers[pointer] = buffer  # kept for the life of the process: one per subscription
        return buffer

    def take(self, subscription: Subscription) -> tuple[Any, dict] | None:
        """(message, info) from ``subscription`` (its handle entered), None if there was nothing."""
        pointer = subscription.handle.pointer
        with self._lock:
            buffer = self._buffer(pointer)
            info = _MessageInfo()
            result = self._take(pointer, ctypes.byref(buffer), ctypes.byref(info), None)
            if result == RCL_RET_SUBSCRIPTION_TAKE_FAILED:
                return None
            if result != RCL_RET_OK:
                self._reset_error()
                raise RuntimeError(
                    f"rcl_take_serialized_message failed on {subscription.topic_name}: {result}"
                )
            data = ctypes.string_at(buffer.buffer, buffer.buffer_length)
        identifier = (info.publisher_gid.implementation_identifier or b"").decode(errors="replace")
        if identifier != self._identifier:
            self.available = False
            self.problem = (
                f"rmw_message_info_t does not have the layout of rmw 7 (the gid names rmw {identifier!r}, the "
                f"running one is {self._identifier!r}): publishers are not told apart"
            )
            gid = None
        else:
            gid = bytes(info.publisher_gid.data)
        message_info = {
            "source_timestamp": info.source_timestamp,
            "received_timestamp": info.received_timestamp,
            "publication_sequence_number": info.publication_sequence_number,
            "reception_sequence_number": info.reception_sequence_number,
        }
        if gid is not None:
            message_info["publisher_gid"] = gid
        return deserialize_message(data, subscription.msg_type), message_info


_TAKER: _Taker | None = None


def taker() -> _Taker:
    global _TAKER
    if _TAKER is None:
        _TAKER = _Taker()
    return _TAKER


def mark(subscription: Subscription) -> None:
    """Have :class:`PublisherAwareExecutor` take this subscription's messages with their publisher's gid.

    The subscription's callback must take (message, info).
    """
    setattr(subscription, _MARK, True)


def gid_text(gid: bytes | list[int] | tuple[int, ...]) -> str:
    """A gid as dotted hex, e.g. 01.0f.78.fd.e7.0c.39.ac.00.00.00.00.00.00.24.03 (all 16 bytes)."""
    return ".".join(f"{b:02x}" for b in bytes(gid)[:GID_SIZE])


class PublisherAwareExecutor(SingleThreadedExecutor):
    """A SingleThreadedExecutor that takes marked subscriptions through rcl with their publisher gids."""

    def _take_subscription(self, sub):  # rclpy's (private) hook: where its executor takes a ready message
        take = taker()
        if not getattr(sub, _MARK, False) or not take.available:
            return super()._take_subscription(sub)
        try:
            with sub.handle:
                taken = take.take(sub)
                if taken is None:
                    return None

                async def _execute() -> None:
                    await await_or_execute(sub.callback, *taken)

                return _execute
        except InvalidHandle:
            return None  # destroyed meanwhile, as rclpy's own take handles it
