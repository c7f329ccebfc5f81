"""Decoding one MCAP channel's messages into numeric columns.

Each channel gets a :class:`ChannelDecoder` chosen by its message encoding and schema:

- ROS 2 CDR of a type with a fast kernel (:mod:`groanlab.io.mcap_cdr`): numpy arrays
  straight from the chunk buffer; messages the kernel flags go through the general path;
- groanlab's ``SampleBatch`` (:mod:`groanlab.io.mcap_batched`), CDR or JSON: blocks;
- any other ROS 2 message (``mcap_ros2``), protobuf (``mcap_protobuf``) and JSON: one
  decoded object per message, flattened to ``field.path`` -> number (nested fields
  joined by ``.``, array elements as ``[i]``; strings and byte arrays are skipped).

The header stamp (``header.stamp`` of ROS messages, a top-level protobuf/JSON
``timestamp``) gives the sample time and is not itself a channel.
"""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groanlab.errors import FormatError, GroanlabError
from groanlab.io import mcap_batched, mcap_cdr
from groanlab.io.mcap_records import ChannelRecord, SchemaRecord

#: (seconds field, nanoseconds field) pairs recognised as the message's own time stamp.
STAMP_FIELDS = (("header.stamp.sec", "header.stamp.nanosec"),
                ("stamp.sec", "stamp.nanosec"),
                ("timestamp.seconds", "timestamp.nanos"),
                ("timestamp.sec", "timestamp.nsec"))


class UnsupportedEncoding(GroanlabError):
    """A channel whose message encoding or schema groanlab cannot decode."""


@dataclass
class ChannelColumns:
    """Everything decoded for one channel: per-message times, columns and batches.

    Messages arrive in pieces (one per :meth:`add`); ``columns`` maps field path ->
    list of (piece number, message indices within the piece or ``None`` for all of
    them, values).
    """

    topic: str
    schema: str
    n_messages: int = 0
    log_ns: list[np.ndarray] = field(default_factory=list)
    stamp_ns: list[np.ndarray] = field(default_factory=list)
    columns: dict[str, list[tuple[int, np.ndarray | None, np.ndarray]]] = field(
        default_factory=dict)
    batches: list[mcap_batched.Batch] = field(default_factory=list)
    rejected: int = 0
    first_error: str = ""

    def add(self, log_ns: np.ndarray, stamp_ns: np.ndarray | None,
            columns: dict[str, tuple[np.ndarray | None, np.ndarray]]) -> None:
        """Append decoded messages (``stamp_ns`` -1 where the message has no stamp).

        ``columns`` maps path -> (indices of the messages having that field, values);
        indices ``None`` mean every message has it.
        """
        piece = len(self.log_ns)
        self.log_ns.append(log_ns)
        self.stamp_ns.append(np.full(log_ns.size, -1, np.int64) if stamp_ns is None
                             else stamp_ns)
        for path, (idx, values) in columns.items():
            self.columns.setdefault(path, []).append((piece, idx, values))
        self.n_messages += log_ns.size

    def column(self, path: str) -> tuple[np.ndarray | None, np.ndarray]:
        """(message indices or ``None`` when every message has ``path``, values).

        The pieces of ``path`` are released (each column is assembled once).
        """
        pieces = self.columns.pop(path)
        values = np.concatenate([v for _, _, v in pieces])
        if len(pieces) == len(self.log_ns) and all(idx is None for _, idx, _ in pieces):
            return None, values
        starts = np.cumsum([0] + [t.size for t in self.log_ns])
        idx = np.concatenate([starts[k] + (np.arange(v.size) if ix is None else ix)
                              for k, ix, v in pieces])
        return idx, values


# ===================================================================== flattening
def flatten(obj: Any, prefix: str, out: dict[str, float]) -> None:
    """Add every numeric leaf of ``obj`` to ``out`` as ``path -> float``."""
    if isinstance(obj, bool | int | float):
        out[prefix] = float(obj)
    elif isinstance(obj, dict):
        for key, value in obj.items():
            flatten(value, f"{prefix}.{key}" if prefix else str(key), out)
    elif isinstance(obj, list | tuple):
        for i, value in enumerate(obj):
            flatten(value, f"{prefix}[{i}]", out)
    elif hasattr(obj, "DESCRIPTOR") and hasattr(obj, "ListFields"):
        _flatten_protobuf(obj, prefix, out)
    elif hasattr(obj, "__slots__"):
        for key in obj.__slots__:
            flatten(getattr(obj, key), f"{prefix}.{key}" if prefix else key, out)


def _flatten_protobuf(msg: Any, prefix: str, out: dict[str, float]) -> None:
    for fd in msg.DESCRIPTOR.fields:
        value = getattr(msg, fd.name)
        path = f"{prefix}.{fd.name}" if prefix else fd.name
        if fd.type in (fd.TYPE_STRING, fd.TYPE_BYTES):
            continue
        if _is_repeated(fd):
            for i, item in enumerate(value):
                flatten(item, f"{path}[{i}]", out)
        elif fd.type == fd.TYPE_MESSAGE:
            if msg.HasField(fd.name):
                _flatten_protobuf(value, path, out)
        else:
            out[path] = float(value)


def _is_repeated(fd: Any) -> bool:
    repeated = getattr(fd, "is_repeated", None)  # protobuf >= 6 (upb) drops .label
    if repeated is not None:
        return bool(repeated)
    return fd.label == fd.LABEL_REPEATED


def _split_stamp(flat: dict[str, float]) -> int:
    for sec, nsec in STAMP_FIELDS:
        if sec in flat and nsec in flat:
            return int(flat.pop(sec)) * 1_000_000_000 + int(flat.pop(nsec))
    return -1


# ===================================================================== decoders
def _object_decoder(channel: ChannelRecord, schema: SchemaRecord | None
                    ) -> Callable[[bytes], Any]:
    enc = channel.message_encoding
    if enc == "json":
        return json.loads
    if schema is None:
        raise UnsupportedEncoding(f"topic {channel.topic}: {enc} messages without a schema")
    try:
        if enc == "cdr" and schema.encoding == "ros2msg":
            from mcap_ros2._dynamic import generate_dynamic

            with contextlib.redirect_stderr(io.StringIO()):  # its parser prints errors
                types = generate_dynamic(schema.name, schema.data.decode("utf-8"))
            return types[schema.name]
        if enc == "protobuf" and schema.encoding == "protobuf":
            from mcap_protobuf.decoder import DecoderFactory

            decoder = DecoderFactory().decoder_for(enc, _LibrarySchema(schema))
            if decoder is not None:
                return decoder
    except Exception as exc:
        raise UnsupportedEncoding(f"topic {channel.topic}: cannot parse its {schema.encoding} "
                                  f"schema {schema.name!r} ({type(exc).__name__}: {exc})"
                                  ) from None
    raise UnsupportedEncoding(f"topic {channel.topic}: unsupported message encoding {enc!r} "
                              f"(schema {schema.name!r}, {schema.encoding or 'no'} encoding)")


@dataclass(frozen=True)
class _LibrarySchema:
    """The attributes of ``mcap.records.Schema`` that mcap_protobuf reads."""

    record: SchemaRecord

    @property
    def id(self) -> int:
        return self.record.id

    @property
    def name(self) -> str:
        return self.record.name

    @property
    def encoding(self) -> str:
        return self.record.encoding

    @property
    def data(self) -> bytes:
        return self.record.data


def _looks_batched(payload: bytes) -> bool:
    """True if a JSON payload is an object with the SampleBatch keys."""
    try:
        obj = json.loads(payload)
    except ValueError:
        return False
    return isinstance(obj, dict) and mcap_batched.JSON_KEYS <= obj.keys()


class ChannelDecoder:
    """Decodes one channel's messages, chunk by chunk, into a :class:`ChannelColumns`."""

    def __init__(self, channel: ChannelRecord, schema: SchemaRecord | None, what: str) -> None:
        self.channel, self.what = channel, what
        name = schema.name if schema is not None else ""
        self.out = ChannelColumns(channel.topic, name)
        enc = channel.message_encoding
        self.batched = mcap_cdr.canonical_type(name) == mcap_batched.SCHEMA_NAME
        self.fast = (enc == "cdr" and schema is not None and schema.encoding == "ros2msg"
                     and mcap_cdr.fast_decodable(name))
        self._decode_object = None if (self.batched and enc == "cdr") else \
            _object_decoder(channel, schema)

    def decode(self, buf: np.ndarray, offs: np.ndarray, lens: np.ndarray,
               log_ns: np.ndarray) -> None:
        """Decode the payloads ``buf[offs[i]:offs[i]+lens[i]]`` logged at ``log_ns``."""
        if (self.channel.message_encoding == "json" and not self.batched and offs.size
                and self.out.n_messages == 0):
            self.batched = _looks_batched(bytes(memoryview(buf)[offs[0]:offs[0] + lens[0]]))
        if self.batched:
            self._decode_batches(buf, offs, lens)
            return
        if self.fast:
            dec = mcap_cdr.decode_fast(self.out.schema, buf, offs, lens)
            self.out.add(log_ns[dec.ok], dec.stamp_ns,
                         {path: (None, values) for path, values in dec.columns.items()})
            rest = ~dec.ok
            offs, lens, log_ns = offs[rest], lens[rest], log_ns[rest]
        if offs.size:
            self._decode_objects(buf, offs, lens, log_ns)

    def _decode_objects(self, buf: np.ndarray, offs: np.ndarray, lens: np.ndarray,
                        log_ns: np.ndarray) -> None:
        view = memoryview(buf)
        kept, stamps, columns = [], [], {}
        for i in range(offs.size):
            payload = bytes(view[offs[i]:offs[i] + lens[i]])
            try:
                obj = self._decode_object(payload)
            except Exception as exc:
                self._reject(exc)
                continue
            flat: dict[str, float] = {}
            flatten(obj, "", flat)
            stamps.append(_split_stamp(flat))
            row = len(kept)
            kept.append(i)
            for path, value in flat.items():
                idx, values = columns.setdefault(path, ([], []))
                idx.append(row)
                values.append(value)
        if kept:
            self.out.add(log_ns[kept], np.asarray(stamps, np.int64),
                         {p: (np.asarray(ix, np.int64), np.asarray(v, np.float64))
                          for p, (ix, v) in columns.items()})

    def _decode_batches(self, buf: np.ndarray, offs: np.ndarray, lens: np.ndarray) -> None:
        view = memoryview(buf)
        for off, length in zip(offs.tolist(), lens.tolist(), strict=True):
            payload = view[off:off + length]
            try:
                if self.channel.message_encoding == "json":
                    batch = mcap_batched.decode_json(json.loads(bytes(payload)), self.what)
                else:
                    batch = mcap_batched.decode_cdr(payload, self.what)
            except (FormatError, ValueError, UnicodeDecodeError) as exc:
                self._reject(exc)
                continue
            self.out.batches.append(batch)
            self.out.n_messages += 1

    def _reject(self, exc: Exception) -> None:
        self.out.rejected += 1
        if not self.out.first_error:
            self.out.first_error = f"{type(exc).__name__}: {exc}"[:200]
