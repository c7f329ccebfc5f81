"""MCAP container layer: records, chunks and the summary index, read defensively.

groanlab reads the MCAP container itself (https://mcap.dev/spec) instead of through the
mcap library's readers, for three reasons: record scanning in a numba kernel gives
numpy arrays of message offsets (the ROS 2 fast path decodes from them without one
Python object per message); a truncated file or a damaged chunk is recovered up to the
damage instead of aborting; and every length read from the file is checked against
the file size and :data:`MAX_CHUNK_BYTES` before anything is allocated, so a header
claiming absurd sizes (a decompression bomb) is refused before memory runs out.

All integers in MCAP are little endian. A record is ``opcode (u8) | length (u64) |
content``; strings are ``u32 length | UTF-8``; byte arrays ``u32`` or ``u64`` length.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

import numba
import numpy as np

from groanlab.errors import FormatError

MAGIC = b"\x89MCAP0\r\n"

OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
OP_CHUNK_INDEX, OP_STATISTICS, OP_DATA_END = 8, 11, 15

#: Largest decompressed chunk groanlab accepts (bytes). Chunks written by loggers are
#: typically 1-10 MB; a larger claim is treated as a decompression bomb.
MAX_CHUNK_BYTES = 1 << 30

#: Bytes of a message record's content before its payload: channel id (u16),
#: sequence (u32), log time (u64), publish time (u64).
MESSAGE_PREFIX = 22

_FOOTER_RECORD = 1 + 8 + 20


class ResourceLimitError(FormatError):
    """A size read from the file is beyond what groanlab accepts (never recovered)."""


@dataclass(frozen=True)
class SchemaRecord:
    """An MCAP Schema record: ``id``, ``name``, ``encoding`` and the schema ``data``."""

    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True)
class ChannelRecord:
    """An MCAP Channel record: ``id``, ``schema_id``, ``topic``, ``message_encoding``,
    ``metadata`` (its key/value map, in file order)."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class ChunkRef:
    """Where a chunk's compressed records are in the file, and what its header claims.

    ``start_ns``/``end_ns`` are the log times of its first and last messages (ns),
    ``data_offset``/``data_length`` locate the compressed records in the file and
    ``available`` is how many of those bytes exist (fewer when the file is truncated).
    """

    number: int
    offset: int
    start_ns: int
    end_ns: int
    uncompressed_size: int
    crc: int
    compression: str
    data_offset: int
    data_length: int
    available: int


@dataclass
class McapLayout:
    """Everything located without decompressing a chunk.

    ``loose`` holds record arrays (see :func:`scan_records`) of the messages written
    outside chunks; ``damage`` lists what was found broken, one line each.
    """

    schemas: dict[int, SchemaRecord] = field(default_factory=dict)
    channels: dict[int, ChannelRecord] = field(default_factory=dict)
    chunks: list[ChunkRef] = field(default_factory=list)
    loose: list[tuple[np.ndarray, ...]] = field(default_factory=list)
    damage: list[str] = field(default_factory=list)
    indexed: bool = False
    message_counts: dict[int, int] = field(default_factory=dict)


# ===================================================================== numba scanning
@numba.njit(cache=True)
def _u64(buf, pos):
    value = np.uint64(0)
    for k in range(8):
        value |= np.uint64(buf[pos + k]) << np.uint64(8 * k)
    return value


@numba.njit(cache=True)
def _scan(buf, start, end, out_op, out_off, out_len, out_chan, out_time, fill):
    """Walk the records in ``buf[start:end]``; return (count, end of last complete)."""
    pos = start
    n = 0
    while pos + 9 <= end:
        length = _u64(buf, pos + 1)
        if length > np.uint64(end - pos - 9):
            break
        if fill:
            op = buf[pos]
            out_op[n] = op
            out_off[n] = pos + 9
            out_len[n] = np.int64(length)
            if op == 5 and length >= 22:
                out_chan[n] = np.int64(buf[pos + 9]) | (np.int64(buf[pos + 10]) << 8)
                out_time[n] = np.int64(_u64(buf, pos + 15))
            else:
                out_chan[n] = -1
                out_time[n] = 0
        pos += 9 + np.int64(length)
        n += 1
    return n, pos


def scan_records(buf: np.ndarray, start: int, end: int) -> tuple[tuple[np.ndarray, ...], int]:
    """Locate every complete record in ``buf[start:end]``.

    Returns
    -------
    records : tuple of ndarray
        ``(opcode, content_offset, content_length, channel_id, log_time_ns)``, one
        entry per record; ``channel_id`` is -1 for records that are not messages.
    stop : int
        Offset just past the last complete record (``end`` unless truncated).
    """
    empty = np.empty(0, np.int64)
    n, stop = _scan(buf, start, end, np.empty(0, np.uint8), empty, empty, empty, empty, False)
    arrays = (np.empty(n, np.uint8), *(np.empty(n, np.int64) for _ in range(4)))
    _scan(buf, start, end, *arrays, True)
    return arrays, int(stop)


# ===================================================================== record parsing
class _Cursor:
    """Bounds-checked little-endian reads from one record's content."""

    def __init__(self, buf: memoryview, start: int, end: int, what: str) -> None:
        self.buf, self.pos, self.end, self.what = buf, start, end, what

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise FormatError(f"{self.what}: record field runs past the record end")
        out = bytes(self.buf[self.pos:self.pos + n])
        self.pos += n
        return out

    def unpack(self, fmt: str) -> tuple:
        return struct.unpack("<" + fmt, self.take(struct.calcsize("<" + fmt)))

    def string(self) -> str:
        (n,) = self.unpack("I")
        try:
            return self.take(n).decode("utf-8")
        except UnicodeDecodeError:
            raise FormatError(f"{self.what}: a string is not valid UTF-8") from None


def parse_schema(buf: memoryview, off: int, length: int, what: str) -> SchemaRecord:
    """Parse a Schema record's content at ``buf[off:off+length]``."""
    cur = _Cursor(buf, off, off + length, what)
    (sid,) = cur.unpack("H")
    name, encoding = cur.string(), cur.string()
    (n,) = cur.unpack("I")
    return SchemaRecord(sid, name, encoding, cur.take(n))


def parse_channel(buf: memoryview, off: int, length: int, what: str) -> ChannelRecord:
    """Parse a Channel record's content, its metadata map included (key/value strings)."""
    cur = _Cursor(buf, off, off + length, what)
    cid, schema_id = cur.unpack("HH")
    topic, encoding = cur.string(), cur.string()
    metadata: list[tuple[str, str]] = []
    try:  # the map only carries hints (groanlab's roles): a damaged one is ignored
        (n,) = cur.unpack("I")
        end = min(cur.pos + n, off + length)
        while cur.pos < end:
            metadata.append((cur.string(), cur.string()))
    except FormatError:
        metadata = []
    return ChannelRecord(cid, schema_id, topic, encoding, tuple(metadata))


def _chunk_ref(buf: memoryview, number: int, offset: int, length: int, file_size: int,
               what: str) -> ChunkRef:
    content = offset + 9
    end = min(content + length, file_size)
    cur = _Cursor(buf, content, end, f"{what}: chunk {number} at byte {offset}")
    start_ns, end_ns, size, crc = cur.unpack("QQQI")
    compression = cur.string()
    (data_length,) = cur.unpack("Q")
    available = max(0, min(data_length, end - cur.pos))
    return ChunkRef(number, offset, start_ns, end_ns, size, crc, compression, cur.pos,
                    data_length, available)


def collect_definitions(layout: McapLayout, buf: memoryview, records: tuple[np.ndarray, ...],
             what: str) -> None:
    """Add the Schema and Channel records among ``records`` to ``layout``."""
    ops, offs, lens = records[:3]
    for i in np.flatnonzero((ops == OP_SCHEMA) | (ops == OP_CHANNEL)):
        off, length = int(offs[i]), int(lens[i])
        if ops[i] == OP_SCHEMA:
            schema = parse_schema(buf, off, length, what)
            layout.schemas[schema.id] = schema
        else:
            chan = parse_channel(buf, off, length, what)
            layout.channels[chan.id] = chan


# ===================================================================== whole-file layout
def read_layout(buf: np.ndarray, what: str) -> McapLayout:
    """Locate schemas, channels and chunks of the MCAP file held in ``buf``.

    Uses the summary section (chunk indexes) when the footer is intact; otherwise
    walks the data section record by record, noting truncation in ``damage``.

    Raises
    ------
    FormatError
        When the file does not start with the MCAP magic.
    """
    view = memoryview(buf)
    size = buf.size
    if size < len(MAGIC) or bytes(view[:len(MAGIC)]) != MAGIC:
        head = bytes(view[:len(MAGIC)])
        raise FormatError(f"{what}: not an MCAP file (bad magic {head!r}, expected {MAGIC!r}; "
                          "line endings rewritten by a text transfer?)")
    summary = _summary_layout(buf, view, what)
    if summary is not None:
        return summary
    return _linear_layout(buf, view, what)


def _summary_layout(buf: np.ndarray, view: memoryview, what: str) -> McapLayout | None:
    size = buf.size
    tail = size - len(MAGIC) - _FOOTER_RECORD
    if tail < len(MAGIC) or bytes(view[size - len(MAGIC):]) != MAGIC:
        return None
    if view[tail] != OP_FOOTER:
        return None
    summary_start, _, _ = struct.unpack("<QQI", view[tail + 9:tail + 29])
    if summary_start == 0 or not len(MAGIC) <= summary_start < tail:
        return None
    records, stop = scan_records(buf, summary_start, tail)
    if stop != tail:
        return None
    layout = McapLayout(indexed=True)
    try:
        collect_definitions(layout, view, records, f"{what} (summary)")
        ops, offs, lens = records[:3]
        for i in np.flatnonzero(ops == OP_STATISTICS):
            layout.message_counts = _channel_counts(view, int(offs[i]), int(lens[i]), what)
        for i in np.flatnonzero(ops == OP_CHUNK_INDEX):
            cur = _Cursor(view, int(offs[i]), int(offs[i] + lens[i]), f"{what}: chunk index")
            _, _, chunk_offset, chunk_length = cur.unpack("QQQQ")
            if chunk_offset + chunk_length > summary_start or view[chunk_offset] != OP_CHUNK:
                return None
            layout.chunks.append(_chunk_ref(view, len(layout.chunks), chunk_offset,
                                            chunk_length - 9, size, what))
    except (FormatError, IndexError):
        return None
    if not layout.chunks:
        return None  # messages outside chunks: only a linear scan finds them
    return layout


def _channel_counts(view: memoryview, off: int, length: int, what: str) -> dict[int, int]:
    """Channel id -> message count from a Statistics record."""
    cur = _Cursor(view, off, off + length, f"{what}: statistics")
    cur.unpack("QHIIIIQQ")
    (size,) = cur.unpack("I")
    pairs = cur.take(size)
    return {cid: count for cid, count in struct.iter_unpack("<HQ", pairs[:size - size % 10])}


def _linear_layout(buf: np.ndarray, view: memoryview, what: str) -> McapLayout:
    size = buf.size
    records, stop = scan_records(buf, len(MAGIC), size)
    layout = McapLayout()
    collect_definitions(layout, view, records, what)
    ops, offs, lens = records[:3]
    for i in np.flatnonzero(ops == OP_CHUNK):
        layout.chunks.append(_chunk_ref(view, len(layout.chunks), int(offs[i]) - 9,
                                        int(lens[i]), size, what))
    if np.any(ops == OP_MESSAGE):
        layout.loose.append(tuple(a[ops == OP_MESSAGE] for a in records))
    ended = ops.size and ops[-1] == OP_FOOTER and bytes(view[stop:]) == MAGIC
    if not ended and stop < size:
        _note_truncated_tail(layout, view, stop, size, what)
    elif not ended:
        layout.damage.append(f"file ends at byte {size} without a footer (no summary)")
    return layout


def _note_truncated_tail(layout: McapLayout, view: memoryview, stop: int, size: int,
                         what: str) -> None:
    """The record at ``stop`` runs past the end: keep a partial chunk, note the loss."""
    if view[stop] == OP_CHUNK and stop + 9 + 8 * 3 + 4 + 4 <= size:
        try:
            (length,) = struct.unpack("<Q", view[stop + 1:stop + 9])
            layout.chunks.append(_chunk_ref(view, len(layout.chunks), stop, length, size,
                                            what))
            layout.damage.append(f"file truncated at byte {size}, inside chunk "
                                 f"{len(layout.chunks) - 1}")
            return
        except FormatError:
            pass
    layout.damage.append(f"file truncated at byte {size}: the record at byte {stop} "
                         "is incomplete")


# ===================================================================== chunk contents
def chunk_records(buf: np.ndarray, chunk: ChunkRef, what: str) -> tuple[np.ndarray, list[str]]:
    """Decompress and check one chunk; return its records buffer and the damage found.

    A truncated chunk yields what decompresses from the bytes present; a CRC mismatch
    or a size mismatch is raised as :class:`FormatError` naming the chunk.
    """
    name = f"{what}: chunk {chunk.number} at byte {chunk.offset}"
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise ResourceLimitError(f"{name} claims {chunk.uncompressed_size} bytes "
                                 f"uncompressed, above the limit of {MAX_CHUNK_BYTES} "
                                 "(refused: decompression bomb)")
    data = buf[chunk.data_offset:chunk.data_offset + chunk.available]
    truncated = chunk.available < chunk.data_length
    damage = [f"chunk {chunk.number} is truncated"] if truncated else []
    if chunk.compression == "":
        out = data
    elif chunk.compression in ("zstd", "lz4"):
        out = np.frombuffer(_decompress(chunk.compression, data, chunk.uncompressed_size,
                                        truncated, name), np.uint8)
    else:
        raise FormatError(f"{name}: unknown compression {chunk.compression!r}")
    if truncated:
        return out, damage
    if out.size != chunk.uncompressed_size:
        raise FormatError(f"{name}: decompressed to {out.size} bytes, header says "
                          f"{chunk.uncompressed_size}")
    if chunk.crc != 0 and zlib.crc32(out) != chunk.crc:
        raise FormatError(f"{name}: CRC check failed (chunk damaged)")
    return out, damage


def _decompress(compression: str, data: np.ndarray, limit: int, partial: bool,
                name: str) -> bytes:
    """Decompress at most ``limit`` bytes; a truncated input yields what decodes from it."""
    import lz4.frame
    import zstandard

    try:
        if not partial:
            if compression == "zstd":
                if zstandard.frame_content_size(data) > limit:  # else it would be allocated
                    raise ResourceLimitError(f"{name}: decompresses to more than the {limit} "
                                             "bytes its header claims (refused)")
                return zstandard.ZstdDecompressor().decompress(data, max_output_size=limit)
            dec = lz4.frame.LZ4FrameDecompressor()
            out = dec.decompress(data, max_length=limit)
            if not dec.eof and not dec.needs_input:  # output left beyond the claimed size
                raise ResourceLimitError(f"{name}: decompresses to more than the {limit} "
                                         "bytes its header claims (refused)")
            return out
        return _decompress_prefix(compression, data, limit, name)
    except (zstandard.ZstdError, RuntimeError) as exc:
        raise FormatError(f"{name}: {compression} data are damaged ({exc})") from None


def _decompress_prefix(compression: str, data: np.ndarray, limit: int, name: str) -> bytes:
    import lz4.frame
    import zstandard

    dec = (zstandard.ZstdDecompressor().decompressobj() if compression == "zstd"
           else lz4.frame.LZ4FrameDecompressor())
    pieces, total, step = [], 0, 1 << 16
    raw = memoryview(data)
    try:
        for pos in range(0, len(raw), step):
            piece = dec.decompress(bytes(raw[pos:pos + step]))
            total += len(piece)
            if total > limit:
                raise ResourceLimitError(f"{name}: decompresses to more than the {limit} bytes "
                                         "its header claims (refused)")
            pieces.append(piece)
    except (zstandard.ZstdError, RuntimeError):
        pass  # the damage: keep what decoded before it
    return b"".join(pieces)
