"""Fast ROS 2 CDR decoders: known message types straight into numpy arrays.

A per-sample ROS 2 log holds one small message per sample; decoding each through
``mcap_ros2`` builds one Python object per message. Here a numba kernel walks the
payloads located by :func:`groanlab.io.mcap.records.scan_records` and copies their
numeric fields into preallocated arrays, message by message, computing each offset
from that message's own CDR encapsulation header (endianness) and string lengths
(``header.frame_id`` is variable-length, so the position of the first float64 depends
on it and on CDR's alignment of 8-byte values to multiples of 8 from the payload
origin, which is just after the 4-byte encapsulation header).

A message the kernel cannot decode exactly (another CDR variant such as XCDR2 or a
parameter list, a length that disagrees with the layout) is flagged, never guessed:
the caller decodes it through the general ``mcap_ros2`` path instead.

Supported layouts (fields in schema order, all float64 after the header):

- ``sensor_msgs/msg/Imu``: orientation x y z w, orientation_covariance[9],
  angular_velocity x y z, angular_velocity_covariance[9], linear_acceleration x y z,
  linear_acceleration_covariance[9] (37 values);
- ``geometry_msgs/msg/Vector3Stamped``: vector x y z;
- ``std_msgs/msg/Float64MultiArray`` with an empty ``layout.dim``: layout.data_offset
  and data[0..n-1], n the same for every message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from groanlab._util import kernel_cache

kernel_cache.install()  # before the cache=True kernels below

_XYZ = ("x", "y", "z")


def _vec(prefix: str, names=_XYZ) -> list[str]:
    return [f"{prefix}.{c}" for c in names]


def _cov(prefix: str) -> list[str]:
    return [f"{prefix}[{k}]" for k in range(9)]


#: Field paths of the float64 block after the header, per known stamped type.
STAMPED_FIELDS: dict[str, list[str]] = {
    "sensor_msgs/msg/Imu": (
        _vec("orientation", ("x", "y", "z", "w")) + _cov("orientation_covariance")
        + _vec("angular_velocity") + _cov("angular_velocity_covariance")
        + _vec("linear_acceleration") + _cov("linear_acceleration_covariance")
    ),
    "geometry_msgs/msg/Vector3Stamped": _vec("vector"),
}

#: SI unit of the fields whose unit the ROS message definition states (REP 103).
FIELD_UNITS: dict[str, dict[str, str]] = {
    "sensor_msgs/msg/Imu": {
        **{f: "m/s^2" for f in _vec("linear_acceleration")},
        **{f: "rad/s" for f in _vec("angular_velocity")},
        **{f: "1" for f in _vec("orientation", ("x", "y", "z", "w"))},
    },
}

FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"


def canonical_type(schema_name: str) -> str:
    """``pkg/msg/Type`` for a ROS 2 schema name written ``pkg/msg/Type`` or ``pkg/Type``."""
    parts = schema_name.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return schema_name


def fast_decodable(schema_name: str) -> bool:
    """True if messages of ``schema_name`` have a fast decoder here."""
    name = canonical_type(schema_name)
    return name in STAMPED_FIELDS or name == FLOAT64_MULTI_ARRAY


@dataclass(frozen=True)
class Decoded:
    """Fields decoded from a batch of messages.

    ``ok`` marks the messages decoded here (the others need the general decoder);
    ``stamp_ns`` is the header stamp (``None`` for types without a header); row ``k`` of
    ``block`` (float64) holds field ``fields[k]`` of the ``ok`` messages.
    """

    ok: np.ndarray
    stamp_ns: np.ndarray | None
    fields: tuple[str, ...]
    block: np.ndarray


# ===================================================================== numba kernels
@numba.njit(cache=True)
def _u32(buf, pos, little):
    if little:
        return (np.int64(buf[pos]) | (np.int64(buf[pos + 1]) << 8)
                | (np.int64(buf[pos + 2]) << 16) | (np.int64(buf[pos + 3]) << 24))
    return (np.int64(buf[pos + 3]) | (np.int64(buf[pos + 2]) << 8)
            | (np.int64(buf[pos + 1]) << 16) | (np.int64(buf[pos]) << 24))


@numba.njit(cache=True)
def _copy_doubles(buf, src, out, i, count, little):
    """Bit patterns of ``count`` float64 at ``buf[src:]`` into column ``i`` of uint64 ``out``.

    Field-major output (one row per field): each field's row is read as float64 without
    a transpose.
    """
    for k in range(count):
        value = np.uint64(0)
        at = src + 8 * k
        if little:
            for b in range(8):
                value |= np.uint64(buf[at + b]) << np.uint64(8 * b)
        else:
            for b in range(8):
                value |= np.uint64(buf[at + 7 - b]) << np.uint64(8 * b)
        out[k, i] = value


@numba.njit(cache=True, inline="always")
def _payload(buf, o, length):
    """``(little, base)`` of the plain-CDR payload at ``buf[o:]`` of ``length`` bytes:
    its byte order and where its data start (after the 4-byte encapsulation header);
    ``base`` -1 for anything else (shorter than 16 bytes, XCDR2, a parameter list)."""
    if length < 16 or buf[o] != 0 or buf[o + 1] > 1:
        return False, -1
    return buf[o + 1] == 1, o + 4


@numba.njit(cache=True, inline="always")
def _holds(length, pos, count):
    """The payload of ``length`` bytes is its 4-byte header, ``pos`` bytes, ``count``
    float64 and at most 3 bytes of padding."""
    need = 4 + pos + 8 * count
    return need <= length and length - need <= 3


@numba.njit(cache=True, inline="always")
def _stamped_message(buf, o, length, n_doubles, stamp_ns, out, i):
    """Decode message ``i`` (header stamp, then ``n_doubles`` float64); False if it is
    not of that layout."""
    little, base = _payload(buf, o, length)
    if base < 0:
        return False
    sec = _u32(buf, base, little)
    if sec >= 2147483648:
        sec -= 4294967296  # builtin_interfaces/Time.sec is int32
    pos = (12 + _u32(buf, base + 8, little) + 7) // 8 * 8  # after frame_id, aligned to 8
    if not _holds(length, pos, n_doubles):
        return False
    stamp_ns[i] = sec * 1000000000 + _u32(buf, base + 4, little)
    _copy_doubles(buf, base + pos, out, i, n_doubles, little)
    return True


@numba.njit(cache=True, inline="always")
def _multiarray_message(buf, o, length, n_values, data_offset, out, i):
    """Decode message ``i`` (empty ``layout.dim``, ``data_offset``, ``n_values`` float64);
    False if it is not of that layout."""
    little, base = _payload(buf, o, length)
    if base < 0:
        return False
    if _u32(buf, base, little) != 0 or _u32(buf, base + 8, little) != n_values:
        return False
    pos = 16 if n_values > 0 else 12
    if not _holds(length, pos, n_values):
        return False
    data_offset[i] = _u32(buf, base + 4, little)
    _copy_doubles(buf, base + pos, out, i, n_values, little)
    return True


@numba.njit(cache=True)
def _stamped_kernel(buf, offs, lens, n_doubles, stamp_ns, out, ok):
    for i in range(offs.size):
        ok[i] = _stamped_message(buf, offs[i], lens[i], n_doubles, stamp_ns, out, i)


@numba.njit(cache=True)
def _multiarray_kernel(buf, offs, lens, n_values, data_offset, out, ok):
    for i in range(offs.size):
        ok[i] = _multiarray_message(buf, offs[i], lens[i], n_values, data_offset, out, i)


# ===================================================================== entry point
def decode_fast(schema_name: str, buf: np.ndarray, offs: np.ndarray,
                lens: np.ndarray) -> Decoded:
    """Decode the CDR payloads ``buf[offs[i]:offs[i]+lens[i]]`` of one known type.

    Parameters
    ----------
    schema_name : str
        ROS 2 type, one for which :func:`fast_decodable` is true.
    buf : ndarray of uint8
        The decompressed chunk (or file) holding the payloads.
    offs, lens : ndarray of int64
        Payload offsets and lengths in ``buf`` (bytes).
    """
    name = canonical_type(schema_name)
    n = offs.size
    ok = np.zeros(n, dtype=np.bool_)
    if name in STAMPED_FIELDS:
        fields = STAMPED_FIELDS[name]
        stamp = np.zeros(n, dtype=np.int64)
        raw = np.empty((len(fields), n), dtype=np.uint64)
        _stamped_kernel(buf, offs, lens, len(fields), stamp, raw, ok)
        return Decoded(ok, stamp[ok], tuple(fields), _kept(raw, ok))
    n_values = _multiarray_count(buf, offs, lens)
    data_offset = np.zeros(n, dtype=np.int64)
    raw = np.empty((n_values, n), dtype=np.uint64)
    _multiarray_kernel(buf, offs, lens, n_values, data_offset, raw, ok)
    block = np.vstack([data_offset[ok].astype(np.float64), _kept(raw, ok)])
    fields = ("layout.data_offset", *(f"data[{k}]" for k in range(n_values)))
    return Decoded(ok, None, fields, block)


def _kept(raw: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """float64 rows (one per field) of the decoded messages; no copy when all are."""
    values = raw.view(np.float64)
    return values if ok.all() else values[:, ok]


def _multiarray_count(buf: np.ndarray, offs: np.ndarray, lens: np.ndarray) -> int:
    """Number of values in the first message, from its length (dims assumed empty)."""
    if offs.size == 0 or lens[0] < 16:
        return 0
    return max(0, int(lens[0] - 20) // 8)
