"""Decoding one MCAP channel's messages into numeric columns.

Each channel gets a :class:`ChannelDecoder` chosen by its message encoding and schema:

- ROS 2 CDR of a type with a fast kernel (:mod:`groanlab.io.mcap.cdr`): numpy arrays
  straight from the chunk buffer; messages the kernel flags go through the general path;
- groanlab's ``SampleBatch`` (:mod:`groanlab.io.mcap.batched`), CDR or JSON: blocks;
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
from groanlab.io.mcap import batched, cdr
from groanlab.io.mcap.records import ChannelRecord, SchemaRecord

#: (seconds field, nanoseconds field) pairs recognised as the message's own time stamp.
STAMP_FIELDS = (("header.stamp.sec", "header.stamp.nanosec"),
                ("stamp.sec", "stamp.nanosec"),
                ("timestamp.seconds", "timestamp.nanos"),
                ("timestamp.sec", "timestamp.nsec"))


#: Largest output preallocated from the summary's message count (bytes); pages that are
#: never written are never committed, so an overestimate costs address space only.
PREALLOCATE_BYTES = 4 << 30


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
    blocks: list[tuple[int, tuple[str, ...], np.ndarray]] = field(default_factory=list)
    batches: list[batched.Batch] = field(default_factory=list)
    rejected: int = 0
    first_error: str = ""
    expected: int | None = None
    stamp_field: str = ""
    roles: dict[str, str] = field(default_factory=dict)  # batch row name -> role
    _whole: dict[str, np.ndarray] = field(default_factory=dict)
    _filled: tuple[tuple[str, ...], np.ndarray, int] | None = None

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

    def add_block(self, log_ns: np.ndarray, stamp_ns: np.ndarray | None,
                  fields: tuple[str, ...], block: np.ndarray) -> None:
        """Append messages that all have ``fields``, row ``k`` of ``block`` holding field k.

        With ``expected`` known, blocks are copied straight into one preallocated
        (fields, expected) array; anything unexpected (other fields, more messages)
        falls back to keeping the blocks.
        """
        fits = not self.columns and not self.blocks and self.expected is not None
        if fits and self._filled is None and self.n_messages == 0 and \
                8 * len(fields) * self.expected <= PREALLOCATE_BYTES:
            try:
                self._filled = (fields, np.empty((len(fields), self.expected)), 0)
            except MemoryError:
                self._filled = None
        if fits and self._filled is not None:
            have, whole, at = self._filled
            if have == fields and at + block.shape[1] <= whole.shape[1]:
                whole[:, at:at + block.shape[1]] = block
                self._filled = (have, whole, at + block.shape[1])
                self.add(log_ns, stamp_ns, {})
                return
        self._spill()
        self.add(log_ns, stamp_ns, {})
        self.blocks.append((len(self.log_ns) - 1, fields, block))

    def _spill(self) -> None:
        """Turn the preallocated array into ordinary pieces (indices from message 0)."""
        if self._filled is None:
            return
        fields, whole, at = self._filled
        self._filled = None
        if at:
            self.blocks.insert(0, (0, fields, whole[:, :at]))

    def paths(self) -> list[str]:
        """Every field path decoded, merging blocks into whole columns first.

        When every piece is a block of the same fields, the blocks are copied one by
        one into one (fields, messages) array and released as they go, so the peak
        memory is the result plus one chunk's block.
        """
        if self._filled is not None and not self.blocks and not self.columns:
            fields, whole, at = self._filled
            self._whole = dict(zip(fields, whole[:, :at], strict=True))
            self._filled = None
        self._spill()
        if self.blocks:
            same = {fields for _, fields, _ in self.blocks}
            if len(same) == 1 and len(self.blocks) == len(self.log_ns) and not self.columns:
                fields = same.pop()
                whole = np.empty((len(fields), self.n_messages))
                at = 0
                while self.blocks:
                    _, _, block = self.blocks.pop(0)
                    whole[:, at:at + block.shape[1]] = block
                    at += block.shape[1]
                self._whole = dict(zip(fields, whole, strict=True))
            for piece, fields, block in self.blocks:
                for k, path in enumerate(fields):
                    self.columns.setdefault(path, []).append((piece, None, block[k]))
            self.blocks.clear()
        return [*self._whole, *self.columns]

    def column(self, path: str) -> tuple[np.ndarray | None, np.ndarray]:
        """(message indices or ``None`` when every message has ``path``, values).

        The pieces of ``path`` are released (each column is assembled once).
        """
        if path in self._whole:
            return None, self._whole.pop(path)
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


def _split_stamp(flat: dict[str, float]) -> tuple[int, str]:
    """(stamp ns or -1, the stamp's field path without ``.sec``), removing its fields."""
    for sec, nsec in STAMP_FIELDS:
        if sec in flat and nsec in flat:
            return (int(flat.pop(sec)) * 1_000_000_000 + int(flat.pop(nsec)),
                    sec.rpartition(".")[0])
    return -1, ""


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
    return isinstance(obj, dict) and batched.JSON_KEYS <= obj.keys()


class ChannelDecoder:
    """Decodes one channel's messages, chunk by chunk, into a :class:`ChannelColumns`."""

    def __init__(self, channel: ChannelRecord, schema: SchemaRecord | None, what: str, *,
                 fields: set[str] | None = None, expected: int | None = None) -> None:
        """``fields``: the field paths to keep (``None``: all); ``expected``: the number of
        messages the summary counts for this channel (preallocates the fast path's output).
        """
        self.channel, self.what, self.fields = channel, what, fields
        name = schema.name if schema is not None else ""
        self.out = ChannelColumns(channel.topic, name, expected=expected,
                                  roles=batched.roles_from_metadata(channel.metadata))
        enc = channel.message_encoding
        self.batched = cdr.canonical_type(name) == batched.SCHEMA_NAME
        self.fast = (enc == "cdr" and schema is not None and schema.encoding == "ros2msg"
                     and cdr.fast_decodable(name))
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
            dec = cdr.decode_fast(self.out.schema, buf, offs, lens)
            fields, block = dec.fields, dec.block
            if self.fields is not None:
                keep = [k for k, f in enumerate(fields) if f in self.fields]
                fields, block = tuple(fields[k] for k in keep), block[keep]
            self.out.add_block(log_ns[dec.ok], dec.stamp_ns, fields, block)
            if dec.stamp_ns is not None:
                self.out.stamp_field = "header.stamp"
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
            stamp, stamp_field = _split_stamp(flat)
            stamps.append(stamp)
            self.out.stamp_field = self.out.stamp_field or stamp_field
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
                    batch = batched.decode_json(json.loads(bytes(payload)), self.what)
                else:
                    batch = batched.decode_cdr(payload, self.what)
            except (FormatError, ValueError, UnicodeDecodeError) as exc:
                self._reject(exc)
                continue
            self.out.batches.append(batch)
            self.out.n_messages += 1

    def _reject(self, exc: Exception) -> None:
        self.out.rejected += 1
        if not self.out.first_error:
            self.out.first_error = f"{type(exc).__name__}: {exc}"[:200]
