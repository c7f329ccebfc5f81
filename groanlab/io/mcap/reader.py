"""Reading an MCAP file into a Recording: chunk selection, decoding, recovery, assembly.

The file is memory-mapped read-only. Chunks are chosen from the summary's chunk index
(or the chunk headers when the summary is missing) by log time, so a time window
decompresses only the chunks that overlap it (plus one chunk of margin on each side,
for batches and stamps that lead or lag their log time, and the first chunk, which
fixes the recording start). Only the channels of the requested topics are decoded.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from groanlab.errors import (
    ChannelError,
    DataQualityWarning,
    FormatError,
    GroanlabError,
    RecoveryWarning,
)
from groanlab.io.mcap import records
from groanlab.io.mcap.assemble import assemble
from groanlab.io.mcap.decode import ChannelDecoder, UnsupportedEncoding
from groanlab.recording import Recording


@dataclass
class _Session:
    buf: np.ndarray
    layout: records.McapLayout
    what: str
    topics: set[str] | None
    strict: bool
    fields: dict[str, set[str]] | None = None
    whole_file: bool = True
    decoders: dict[int, ChannelDecoder] = field(default_factory=dict)
    unreadable: dict[str, str] = field(default_factory=dict)
    skipped: set[int] = field(default_factory=set)
    messages: int = 0
    chunks_decoded: int = 0
    lost: list[str] = field(default_factory=list)

    def decoder(self, cid: int) -> ChannelDecoder | None:
        if cid in self.decoders or cid in self.skipped:
            return self.decoders.get(cid)
        chan = self.layout.channels.get(cid)
        if chan is None or (self.topics is not None and chan.topic not in self.topics):
            if chan is None:
                self.lost.append(f"messages on channel id {cid}, which is never defined")
            self.skipped.add(cid)
            return None
        try:
            dec = ChannelDecoder(
                chan, self.layout.schemas.get(chan.schema_id), self.what,
                fields=None if self.fields is None else self.fields.get(chan.topic),
                expected=self.expected_count(cid))
        except UnsupportedEncoding as exc:
            self.unreadable[chan.topic] = str(exc)
            self.skipped.add(cid)
            return None
        self.decoders[cid] = dec
        return dec

    def expected_count(self, cid: int) -> int | None:
        """The summary's message count of channel ``cid`` when it is plausible for this file.

        A count is trusted (to preallocate output) only for a whole-file read and only
        if that many message records could fit in the file's chunks.
        """
        count = self.layout.message_counts.get(cid)
        if count is None or not self.whole_file:
            return None
        room = self.buf.size + sum(min(c.uncompressed_size, records.MAX_CHUNK_BYTES)
                                   for c in self.layout.chunks)
        return count if count <= room // (9 + records.MESSAGE_PREFIX + 4) else None

    def run(self, buf: np.ndarray, recs: tuple[np.ndarray, ...], *, nested: bool) -> None:
        """Decode the message records ``recs`` located in ``buf``."""
        if nested:
            records.collect_definitions(self.layout, memoryview(buf), recs, self.what)
        ops, offs, lens, chans, times = recs
        is_msg = (ops == records.OP_MESSAGE) & (lens >= records.MESSAGE_PREFIX)
        self.messages += int(is_msg.sum())
        for cid in np.unique(chans[is_msg]).tolist():
            dec = self.decoder(cid)
            if dec is None:
                continue
            sel = is_msg & (chans == cid)
            dec.decode(buf, offs[sel] + records.MESSAGE_PREFIX,
                       lens[sel] - records.MESSAGE_PREFIX, times[sel])

    def chunk(self, chunk: records.ChunkRef) -> None:
        try:
            data, damage = records.chunk_records(self.buf, chunk, self.what)
        except records.ResourceLimitError:
            raise
        except FormatError as exc:
            self.recover(f"{exc}; skipped chunk {chunk.number} "
                         f"({chunk.uncompressed_size} bytes of records)")
            return
        recs, stop = records.scan_records(data, 0, data.size)
        self.chunks_decoded += 1
        self.run(data, recs, nested=True)
        if damage or stop != data.size:
            self.lost.append(f"the rest of chunk {chunk.number} after {self.messages} "
                             "complete messages")

    def recover(self, message: str) -> None:
        if self.strict:
            raise FormatError(message)
        warnings.warn(message, RecoveryWarning, stacklevel=4)
        self.layout.damage.append(message)


def map_file(path: str | os.PathLike) -> np.ndarray:
    """The file's bytes as a read-only uint8 array (memory-mapped)."""
    try:
        if os.path.getsize(path) == 0:
            raise FormatError(f"{path}: file is empty")
        return np.asarray(np.memmap(path, dtype=np.uint8, mode="r"))
    except OSError as exc:
        raise GroanlabError(f"{path}: cannot open ({exc.strerror or exc})") from None


def select_chunks(chunks: list[records.ChunkRef], t_from: float | None,
                  t_to: float | None) -> list[records.ChunkRef]:
    """Chunks overlapping the window (s from the earliest log time), one more each side."""
    ordered = sorted(chunks, key=lambda c: (c.start_ns, c.offset))
    if not ordered or (t_from is None and t_to is None):
        return ordered
    start = min(c.start_ns for c in ordered)
    lo = -np.inf if t_from is None else start + t_from * 1e9
    hi = np.inf if t_to is None else start + t_to * 1e9
    hits = [i for i, c in enumerate(ordered) if c.end_ns >= lo and c.start_ns <= hi]
    keep = {0}
    for i in hits:
        keep.update((max(0, i - 1), i, min(len(ordered) - 1, i + 1)))
    return [ordered[i] for i in sorted(keep)]


def read_mcap(path: str | os.PathLike, *, channels: list[str] | None = None,
              t_from: float | None = None, t_to: float | None = None,
              strict: bool = False) -> Recording:
    """Read an MCAP file; see :func:`groanlab.io.mcap.read`."""
    what = str(path)
    buf = map_file(path)
    layout = records.read_layout(buf, what)
    fields: dict[str, set[str]] | None = None
    if channels is not None:
        fields = {}
        for name in channels:
            topic, _, field_path = name.rpartition(":")
            fields.setdefault(topic, set()).add(field_path)
    topics = None if fields is None else set(fields)
    session = _Session(buf, layout, what, topics, strict, fields,
                       whole_file=t_from is None and t_to is None)
    chosen = select_chunks(layout.chunks, t_from, t_to)
    for chunk in chosen:
        session.chunk(chunk)
    for loose in layout.loose:
        session.run(buf, loose, nested=False)
    _report_damage(session)
    rec = assemble([d.out for d in session.decoders.values()], what=what,
                   report=session.recover, window=(t_from, t_to))
    if channels is not None:
        unreadable = sorted(topics & session.unreadable.keys())
        if unreadable:
            raise FormatError(f"{what}: {session.unreadable[unreadable[0]]}")
        missing = [c for c in channels if c not in rec]
        if missing:
            known = _available_names(path)
            raise ChannelError(f"{what}: no channel {missing[0]!r} (channels: "
                               f"{_first_few(known, ', ', limit=100) or 'none'})")
    if not len(rec) and not session.whole_file and (t_from, t_to) != (0.0, 0.0):
        _check_window_has_samples(path, t_from, t_to)
    _check_readable(session, rec)
    if channels is not None:
        rec = rec.select(channels)
    stats = {"indexed": layout.indexed, "chunks": len(layout.chunks),
             "chunks_decoded": session.chunks_decoded, "messages_decoded": session.messages,
             "channels_decoded": len(session.decoders)}
    return rec.window(t_from, t_to).replace(mcap=stats,
                                            warnings=[*rec.meta.get("warnings", []),
                                                      *layout.damage])


def _check_window_has_samples(path: str | os.PathLike, t_from: float | None,
                              t_to: float | None) -> None:
    """ChannelError when the file has numeric channels but none in the window (s)."""
    names = _available_names(path)
    if names and not names[0].startswith("none readable"):
        lo = "start" if t_from is None else f"{t_from:g} s"
        hi = "end" if t_to is None else f"{t_to:g} s"
        raise ChannelError(f"{path}: no samples in the time window {lo} .. {hi} "
                           f"(the file has channels: {_first_few(names, ', ')})")


def _available_names(path: str | os.PathLike) -> list[str]:
    """Channel names of every topic, from the first chunks only (for error messages)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return read_mcap(path, t_from=0.0, t_to=0.0).names
        except GroanlabError as exc:
            return [f"none readable: {exc}"]


def _report_damage(session: _Session) -> None:
    notes = [d for d in session.layout.damage if d.startswith("file ")]
    if not notes and not session.lost:
        return
    session.layout.damage[:] = [d for d in session.layout.damage if d not in notes]
    head = notes[0] if notes else "damaged data"
    lost = "; lost: " + "; ".join(dict.fromkeys(session.lost)) if session.lost else ""
    session.recover(f"{session.what}: {head}: read {session.messages} complete messages{lost}")


def _first_few(items: list[str], sep: str, limit: int = 3) -> str:
    """``items`` joined by ``sep``, at most ``limit`` of them, then how many more."""
    more = f"{sep}and {len(items) - limit} more" if len(items) > limit else ""
    return sep.join(items[:limit]) + more


def _check_readable(session: _Session, rec: Recording) -> None:
    problems = dict(session.unreadable)
    for dec in session.decoders.values():
        out = dec.out
        if out.rejected and out.n_messages == 0:
            problems[out.topic] = (f"topic {out.topic}: none of its {out.rejected} messages "
                                   f"match schema {out.schema!r} ({out.first_error})")
        elif out.rejected:
            session.recover(f"{session.what}: topic {out.topic}: skipped {out.rejected} messages "
                            f"that do not match schema {out.schema!r} ({out.first_error})")
    if not len(rec):
        if problems:
            raise FormatError(f"{session.what}: no readable channel: "
                              + _first_few(list(problems.values()), "; "))
        if session.messages == 0:
            raise FormatError(f"{session.what}: no messages")
        by_type: dict[str, list[str]] = {}
        for chan in session.layout.channels.values():
            schema = session.layout.schemas.get(chan.schema_id)
            by_type.setdefault(schema.name if schema else "no schema", []).append(chan.topic)
        types = [f"{name} on {_first_few(sorted(topics), ', ')}"
                 for name, topics in sorted(by_type.items())]
        raise FormatError(f"{session.what}: no numeric channels (" + _first_few(types, "; ")
                          + ")")
    for problem in problems.values():
        warnings.warn(f"{session.what}: {problem}; reading the other channels",
                      DataQualityWarning, stacklevel=3)
