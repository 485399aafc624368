"""msgpack of a replay's animation, built with numpy: the same bytes as `umsgpack.packb`.

A replay keys every moving object at every display frame; `umsgpack` (pure Python) packs
those keys one small map at a time, which was most of the cost of a replay. Here a track's
keys [{"time": t, "value": [v…]}, …] are laid out as one byte array (each key has the same
layout: a 2-map of "time" → float64 and "value" → a k-array of float64), and the rest of
the command goes through `umsgpack` as before. `tests/viewer/test_packing.py` checks the
bytes against `umsgpack.packb` of meshcat's own lowering.
"""

from __future__ import annotations

import numpy as np
import umsgpack

from t3kr.viewer._meshcat import AnimationTrack

_DOUBLE = 0xCB
_TIME = b"\xa4time"
_VALUE = b"\xa5value"


class PackedBytes:
    """Bytes already msgpack-encoded, to splice into a command (`packb`)."""

    __slots__ = ("data",)

    def __init__(self, data: bytes) -> None:
        self.data = data


def _array_header(length: int) -> bytes:
    if length < 16:
        return bytes([0x90 | length])
    if length < 2**16:
        return b"\xdc" + length.to_bytes(2, "big")
    return b"\xdd" + length.to_bytes(4, "big")


def _map_header(length: int) -> bytes:
    if length < 16:
        return bytes([0x80 | length])
    if length < 2**16:
        return b"\xde" + length.to_bytes(2, "big")
    return b"\xdf" + length.to_bytes(4, "big")


def pack_keys(frames: np.ndarray, values: np.ndarray) -> bytes:
    """The msgpack of [{"time": frames[i], "value": list(values[i])}, …] as umsgpack writes it.

    Args:
        frames: key times [frames], shape (F,).
        values: key values, shape (F, k), k < 16 (a vector3 or a quaternion).
    """
    frames = np.asarray(frames, dtype=float)
    values = np.asarray(values, dtype=float)
    n_keys, width = values.shape
    head = 1 + len(_TIME) + 1  # the map's header, "time", the float64 marker
    row = head + 8 + len(_VALUE) + 1 + 9 * width
    layout = np.zeros((n_keys, row), dtype=np.uint8)
    layout[:, 0] = 0x82
    layout[:, 1:head] = np.frombuffer(_TIME + bytes([_DOUBLE]), dtype=np.uint8)
    layout[:, head : head + 8] = frames.astype(">f8").view(np.uint8).reshape(n_keys, 8)
    start = head + 8
    layout[:, start : start + len(_VALUE) + 1] = np.frombuffer(_VALUE + bytes([0x90 | width]), dtype=np.uint8)
    start += len(_VALUE) + 1
    doubles = layout[:, start:].reshape(n_keys, width, 9)
    doubles[:, :, 0] = _DOUBLE
    doubles[:, :, 1:] = values.astype(">f8").view(np.uint8).reshape(n_keys, width, 8)
    return _array_header(n_keys) + layout.tobytes()


class PackedTrack(AnimationTrack):
    """An `AnimationTrack` whose keys lower to `PackedBytes` (frames (F,), values (F, k) arrays)."""

    __slots__ = ()

    def lower(self) -> dict:
        """As `AnimationTrack.lower`, the keys already packed."""
        keys = PackedBytes(pack_keys(self.frames, self.values))
        return {"name": str("." + self.name), "type": str(self.jstype), "keys": keys}


def packb(obj) -> bytes:
    """The msgpack of a lowered meshcat command that may hold `PackedBytes` (maps, lists, leaves by umsgpack)."""
    if isinstance(obj, PackedBytes):
        return obj.data
    if isinstance(obj, dict):
        return _map_header(len(obj)) + b"".join(packb(key) + packb(value) for key, value in obj.items())
    if isinstance(obj, list | tuple):
        return _array_header(len(obj)) + b"".join(packb(item) for item in obj)
    return umsgpack.packb(obj)
