"""MCAP recordings (first version: read through the mcap library's decoders)."""

from __future__ import annotations

import json
import os
from collections import defaultdict

import numpy as np

from groanlab.errors import ChannelError, FormatError, GroanlabError
from groanlab.recording import Recording, Signal

NAME = "mcap"
SUFFIXES = (".mcap",)
MAGIC = b"\x89MCAP0\r\n"


def sniff(head: bytes) -> bool:
    """True if ``head`` starts with the MCAP magic."""
    return head.startswith(MAGIC)


def _flatten(obj, prefix, out):
    if isinstance(obj, bool):
        out[prefix] = float(obj)
    elif isinstance(obj, (int, float)):
        out[prefix] = float(obj)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _flatten(v, f"{prefix}[{i}]", out)
    elif hasattr(obj, "__slots__"):
        for k in obj.__slots__:
            _flatten(getattr(obj, k), f"{prefix}.{k}" if prefix else k, out)


def read(path: str | os.PathLike, *, channels=None, t_from=None, t_to=None,
         strict: bool = False) -> Recording:
    """Read an MCAP file into a Recording (channels ``topic:field.path``)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory as Ros2Factory

    with open(path, "rb") as fh:
        if not fh.read(8) == MAGIC:
            raise FormatError(f"{path}: not an MCAP file (bad magic)")
        fh.seek(0)
        reader = make_reader(fh)
        samples = defaultdict(list)
        factory = Ros2Factory()
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "json":
                obj = json.loads(message.data)
            else:
                try:
                    obj = factory.decoder_for(channel.message_encoding, schema)(message.data)
                except Exception as exc:  # noqa: BLE001
                    raise GroanlabError(f"{path}: topic {channel.topic}: {exc}") from None
            flat = {}
            _flatten(obj, "", flat)
            for k, v in flat.items():
                samples[f"{channel.topic}:{k}"].append((message.log_time, v))
    if not samples:
        raise FormatError(f"{path}: no numeric channels")
    start = min(t for s in samples.values() for t, _ in s)
    sigs = []
    for name, s in samples.items():
        arr = np.asarray(s, dtype=np.float64)
        sigs.append(Signal.from_times(name, (arr[:, 0] - start) * 1e-9, arr[:, 1]))
    rec = Recording(sigs, {"start_ns": int(start), "time_source": "log_time"})
    if channels is not None:
        missing = [c for c in channels if c not in rec]
        if missing:
            raise ChannelError(f"{path}: no channel {missing[0]!r}")
        rec = rec.select(channels)
    return rec.window(t_from, t_to)
