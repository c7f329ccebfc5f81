"""An lz4 chunk that decodes past the size its header claims is refused, not cut."""

from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest
from mcap.reader import make_reader

from groanlab.errors import GroanlabError
from groanlab.io import mcap
from groanlab.recording import Recording, Signal


@pytest.mark.parametrize("compression", ["lz4", "zstd"])
def test_a_chunk_decoding_past_its_claimed_size_is_refused(tmp_path, compression):
    path = tmp_path / "long.mcap"
    rec = Recording([Signal("pad", np.sin(np.arange(3000) / 9.0), "m/s^2", fs=1000.0)])
    mcap.write(rec, path, compression=compression, chunk_size=4096, batch_samples=100)
    data = bytearray(path.read_bytes())
    with open(path, "rb") as fh:
        first = min(c.chunk_start_offset for c in make_reader(fh).get_summary().chunk_indexes)
    at = first + 9 + 16
    claimed = struct.unpack("<Q", data[at:at + 8])[0]
    data[at:at + 8] = struct.pack("<Q", claimed - 100)  # the chunk decodes 100 bytes more
    data[at + 8:at + 12] = struct.pack("<I", 0)  # no CRC: only the size can tell
    path.write_bytes(bytes(data))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            mcap.read(path)
        except GroanlabError as exc:
            said = [str(exc)]
        else:
            said = [str(w.message) for w in caught]
    assert any("chunk" in s and ("more than" in s or "decompressed to" in s) for s in said), said
