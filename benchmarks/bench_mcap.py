"""MCAP ingest: groanlab's reader against the mcap library's ``iter_decoded_messages``.

Run: ``python benchmarks/bench_mcap.py [--messages N]``. Generates in a temporary folder

- a per-sample ROS 2 ``sensor_msgs/msg/Imu`` log of 1 million messages (zstd chunks),
  read by groanlab (numba fast path) and by ``iter_decoded_messages`` with the
  ``mcap_ros2`` decoder (subsampled: the first 100 000 messages, extrapolated);
- a CDR SampleBatch log (4 channels at 100 kHz, 20 s), uncompressed and zstd, read by
  groanlab, by ``mcap_ros2`` (+ ``numpy.asarray`` of each batch) and compared with a
  plain memory copy of the same float64 bytes (the "memory-copy speed" yardstick);
- a JSON SampleBatch log (4 channels at 100 kHz, 2 s) read by groanlab and by
  ``iter_decoded_messages`` with a ``json.loads`` decoder.

Every case prints the ratio (baseline time / groanlab time), messages/s and peak memory.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _util import peak_memory, report, timed
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

from groanlab.io import mcap
from groanlab.recording import Recording, Signal

BASELINE_SAMPLE = 100_000


class JsonDecoderFactory(McapDecoderFactory):
    """The JSON baseline: ``json.loads`` for every ``json`` message."""

    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


def _library_decode(path: Path, factory, limit: int | None, to_numpy: bool = False) -> int:
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[factory])
        messages = itertools.islice(reader.iter_decoded_messages(log_time_order=False), limit)
        n = 0
        for *_, decoded in messages:
            if to_numpy:
                data = decoded["data"] if isinstance(decoded, dict) else decoded.data
                np.asarray(data, dtype=np.float64)
            n += 1
    return n


def _cpu_seconds(fn) -> float:
    """CPU time of one call (s): robust to other load on a shared machine, unlike wall time."""
    start = time.process_time()
    fn()
    return time.process_time() - start


def _imu_recording(n: int) -> Recording:
    fs = 10_000.0
    t = np.arange(n) / fs
    return Recording([Signal("pad_accel", np.sin(2 * np.pi * 80 * t), "m/s^2", fs=fs,
                             meta={"role": "pad_accel"})], {"start_ns": 1_700_000_000 * 10**9})


def _batched_recording(seconds: float, fs: float = 100_000.0, channels: int = 4) -> Recording:
    n = int(seconds * fs)
    rng = np.random.default_rng(0)
    return Recording([Signal(f"ch{k}", rng.standard_normal(n), "m/s^2", fs=fs)
                      for k in range(channels)], {"start_ns": 1_700_000_000 * 10**9})


def bench_imu(folder: Path, n: int) -> None:
    path = folder / "imu.mcap"
    mcap.write(_imu_recording(n), path, schema="imu")
    print(f"per-sample Imu log: {n} messages, {path.stat().st_size / 2**20:.1f} MB (zstd)")
    ours_s, rec = timed(lambda: mcap.read(path), repeat=3, warmup=1)
    assert rec["/pad/imu:linear_acceleration.x"].n == n
    limit = min(n, BASELINE_SAMPLE)
    base_part, _ = timed(lambda: _library_decode(path, Ros2DecoderFactory(), limit), repeat=1)
    base_s = base_part * n / limit
    note = f" (mcap_ros2 timed on {limit} messages, extrapolated)" if limit < n else ""
    report(f"Imu {n} msgs{note}", ours_s, base_s, baseline="mcap_ros2 iter_decoded_messages",
           ours_bytes=peak_memory(lambda: mcap.read(path)),
           base_bytes=peak_memory(lambda: _library_decode(path, Ros2DecoderFactory(), limit)))
    cpu = _cpu_seconds(lambda: mcap.read(path))
    print(f"  groanlab {n / ours_s / 1e6:.2f} M messages/s wall, {n / cpu / 1e6:.2f} M per "
          f"CPU-second; mcap_ros2 {n / base_s / 1e6:.4f} M messages/s wall")


def bench_batched(folder: Path, seconds: float) -> None:
    rec = _batched_recording(seconds)
    payload = sum(s.values.nbytes for s in rec)
    source = np.concatenate([s.values for s in rec])
    copy_s, _ = timed(lambda: source.copy(), repeat=5)
    for compression in ("none", "zstd"):
        path = folder / f"batched_{compression}.mcap"
        mcap.write(rec, path, batch_samples=10_000, compression=compression)
        ours_s, back = timed(lambda p=path: mcap.read(p), repeat=3, warmup=1)
        assert back["/groanlab/batch:ch0"].n == rec["ch0"].n
        messages = back.meta["mcap"]["messages_decoded"]
        base_s, _ = timed(lambda p=path: _library_decode(p, Ros2DecoderFactory(), None, True),
                          repeat=1)
        report(f"CDR SampleBatch {compression}, {messages} msgs, {payload / 2**20:.0f} MB of "
               "samples", ours_s, base_s, baseline="mcap_ros2 + np.asarray",
               ours_bytes=peak_memory(lambda p=path: mcap.read(p)), size_bytes=payload)
        print(f"  memory copy of the same bytes {copy_s:.3f} s: groanlab is "
              f"{ours_s / copy_s:.1f}x a memory copy ({payload / 2**20 / copy_s:.0f} MB/s); "
              f"groanlab CPU {_cpu_seconds(lambda p=path: mcap.read(p)):.3f} s")


def bench_json(folder: Path, seconds: float) -> None:
    rec = _batched_recording(seconds)
    path = folder / "batched.json.mcap"
    mcap.write(rec, path, schema="json-batched", batch_samples=10_000)
    ours_s, back = timed(lambda: mcap.read(path), repeat=3, warmup=1)
    messages = back.meta["mcap"]["messages_decoded"]
    base_s, _ = timed(lambda: _library_decode(path, JsonDecoderFactory(), None, True), repeat=1)
    report(f"JSON SampleBatch, {messages} msgs, {path.stat().st_size / 2**20:.0f} MB", ours_s,
           base_s, baseline="iter_decoded_messages + json.loads + np.asarray",
           ours_bytes=peak_memory(lambda: mcap.read(path)))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=1_000_000,
                        help="Imu messages in the per-sample log (default 1e6)")
    parser.add_argument("--batched-seconds", type=float, default=20.0)
    parser.add_argument("--json-seconds", type=float, default=2.0)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        bench_imu(folder, args.messages)
        bench_batched(folder, args.batched_seconds)
        bench_json(folder, args.json_seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
