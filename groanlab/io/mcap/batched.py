"""groanlab's batched MCAP schema ``groanlab_msgs/msg/SampleBatch`` (docs/mcap-batched-schema.md).

One message carries a block of uniformly sampled channels: ``t0_ns`` (int64, time of
the first sample, ns since the Unix epoch), ``sample_rate`` (float64, Hz), ``names``
and ``units`` (string[], one per channel) and ``data`` (float64[], channel-major:
channel ``c``'s samples are ``data[c*n:(c+1)*n]``). Encoded as ROS 2 CDR so that any
ROS 2 tool (and ``mcap_ros2``) can read it, while groanlab decodes the data block with
one ``numpy.frombuffer`` per message. The same fields in a JSON message are read too,
with ``data`` either flat (channel-major) or one list per channel.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.errors import FormatError
from groanlab.recording import ROLES

SCHEMA_NAME = "groanlab_msgs/msg/SampleBatch"

SCHEMA_TEXT = """\
# groanlab batched samples: a block of uniformly sampled channels (see
# docs/mcap-batched-schema.md). data is channel-major: n_samples = len(data) / len(names).
int64 t0_ns          # time of the first sample, ns since the Unix epoch
float64 sample_rate  # Hz
string[] names       # channel names, e.g. pad_accel
string[] units       # one SI unit per channel, e.g. m/s^2
float64[] data       # channel 0's samples, then channel 1's, ...
"""

JSON_KEYS = frozenset({"t0_ns", "sample_rate", "names", "data"})

_CDR_LE = b"\x00\x01\x00\x00"


@dataclass(frozen=True)
class Batch:
    """One decoded SampleBatch: ``values`` has shape (channels, samples)."""

    t0_ns: int
    sample_rate: float
    names: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray


def encode(t0_ns: int, sample_rate: float, names: list[str], units: list[str],
           values: np.ndarray) -> bytes:
    """CDR (little endian) payload of one SampleBatch; ``values`` is (channels, samples)."""
    out = bytearray(struct.pack("<qd", int(t0_ns), float(sample_rate)))
    for strings in (names, units):
        _align(out, 4)
        out += struct.pack("<I", len(strings))
        for s in strings:
            _align(out, 4)
            raw = s.encode("utf-8") + b"\x00"
            out += struct.pack("<I", len(raw)) + raw
    block = np.ascontiguousarray(values, dtype="<f8").reshape(-1)
    _align(out, 4)
    out += struct.pack("<I", block.size)
    _align(out, 8)
    return _CDR_LE + bytes(out) + block.tobytes()


def _align(out: bytearray, n: int) -> None:
    out += b"\x00" * (-len(out) % n)


class _Reader:
    def __init__(self, payload: memoryview, what: str) -> None:
        if len(payload) < 4 or payload[0] != 0 or payload[1] not in (0, 1):
            raise FormatError(f"{what}: not a plain CDR payload")
        self.end = "<" if payload[1] == 1 else ">"
        self.data, self.pos, self.what = payload[4:], 0, what

    def scalar(self, fmt: str) -> Any:
        size = struct.calcsize(fmt)
        self.pos += -self.pos % size
        if self.pos + size > len(self.data):
            raise FormatError(f"{self.what}: SampleBatch message is shorter than its fields")
        (value,) = struct.unpack_from(self.end + fmt, self.data, self.pos)
        self.pos += size
        return value

    def count(self, item_bytes: int) -> int:
        n = self.scalar("I")
        if n * item_bytes > len(self.data) - self.pos:
            raise FormatError(f"{self.what}: SampleBatch claims {n} items, more than the "
                              f"{len(self.data)}-byte message holds")
        return n

    def strings(self) -> tuple[str, ...]:
        out = []
        for _ in range(self.count(5)):
            n = self.count(1)
            raw = bytes(self.data[self.pos:self.pos + n])
            self.pos += n
            out.append(raw.rstrip(b"\x00").decode("utf-8", errors="replace"))
        return tuple(out)


def decode_cdr(payload: memoryview, what: str) -> Batch:
    """Decode one CDR SampleBatch payload; every count is checked against its length."""
    reader = _Reader(payload, what)
    t0_ns, rate = reader.scalar("q"), reader.scalar("d")
    names, units = reader.strings(), reader.strings()
    n = reader.count(8)
    reader.pos += -reader.pos % 8
    block = np.frombuffer(reader.data, dtype=reader.end + "f8", count=n, offset=reader.pos)
    return _batch(t0_ns, rate, names, units, block, what)


def decode_json(obj: Mapping[str, Any], what: str) -> Batch:
    """Decode a SampleBatch written as JSON (``data`` flat or one list per channel)."""
    try:
        names = tuple(str(s) for s in obj["names"])
        units = tuple(str(s) for s in obj.get("units", [""] * len(names)))
        data = obj["data"]
        if data and isinstance(data[0], list):
            lengths = {len(row) for row in data}
            if len(lengths) > 1:
                raise FormatError(f"{what}: SampleBatch channels have different lengths")
        block = np.asarray(data, dtype=np.float64).reshape(-1)
        return _batch(int(obj["t0_ns"]), float(obj["sample_rate"]), names, units, block, what)
    except (TypeError, ValueError, KeyError) as exc:
        raise FormatError(f"{what}: malformed JSON SampleBatch ({exc})") from None


def _batch(t0_ns: int, rate: float, names: tuple[str, ...], units: tuple[str, ...],
           block: np.ndarray, what: str) -> Batch:
    if not names:
        raise FormatError(f"{what}: SampleBatch without channel names")
    if len(units) != len(names):
        raise FormatError(f"{what}: SampleBatch has {len(names)} names but {len(units)} units")
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(f"{what}: SampleBatch sample_rate must be > 0 Hz, got {rate}")
    if block.size % len(names):
        raise FormatError(f"{what}: SampleBatch data of {block.size} values do not split "
                          f"into {len(names)} channels")
    return Batch(t0_ns, rate, names, units, block.reshape(len(names), -1))


#: Channel metadata key of groanlab's batched channels: JSON ``{row name: role}``.
ROLES_KEY = "groanlab.roles"


def roles_metadata(roles: dict[str, str]) -> dict[str, str]:
    """The Channel metadata map that records the rows' roles (empty when none is known)."""
    return {ROLES_KEY: json.dumps(roles, sort_keys=True)} if roles else {}


def roles_from_metadata(metadata) -> dict[str, str]:
    """Row name -> role from a Channel record's metadata pairs (unknown roles dropped)."""
    text = dict(metadata).get(ROLES_KEY)
    if not text:
        return {}
    try:
        roles = json.loads(text)
    except ValueError:
        return {}
    if not isinstance(roles, dict):
        return {}
    return {str(k): v for k, v in roles.items() if isinstance(v, str) and v in ROLES}
