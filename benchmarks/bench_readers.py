"""TDMS and MDF 4 reading: groanlab's readers against the libraries' own read to numpy.

    python benchmarks/bench_readers.py [--samples 1e7] [--channels 2] [--repeat 3]

Writes, in a temporary folder, ``--samples`` float64 samples in all (split over
``--channels`` channels at 10 kHz) as a TDMS file (npTDMS ``TdmsWriter``, waveform
properties) and an MF4 file (asammdf, one channel group with a time master), then times
side by side in one process (runs alternating, best of ``--repeat``, file in the page
cache):

- ``groanlab.read(path)``: the reader, unit conversion, value checks, Signals;
- the library alone: ``TdmsFile.read(path)`` and ``channel[:]`` for every channel;
  ``MDF(path)`` and ``mdf.get(name)`` (samples and timestamps) for every channel;

and prints the ratio groanlab / library (target: at most 2).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _util import report, side_by_side

FS = 10_000.0


def _signals(total: int, channels: int) -> dict[str, np.ndarray]:
    n = total // channels
    rng = np.random.default_rng(19)
    t = np.arange(n) / FS
    return {f"Pad accel {k}": np.sin(2 * np.pi * 20 * t + k) + 0.05 * rng.standard_normal(n)
            for k in range(channels)}


def write_tdms(path: Path, signals: dict[str, np.ndarray]) -> None:
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    props = {"wf_increment": 1 / FS, "wf_start_offset": 0.0, "unit_string": "m/s^2",
             "wf_start_time": np.datetime64("2026-05-01T10:00:00", "ns")}
    with TdmsWriter(str(path)) as writer:
        writer.write_segment([RootObject(), GroupObject("rig")]
                             + [ChannelObject("rig", name, values, props)
                                for name, values in signals.items()])


def write_mf4(path: Path, signals: dict[str, np.ndarray]) -> None:
    from asammdf import MDF, Signal

    n = len(next(iter(signals.values())))
    t = np.arange(n) / FS
    mdf = MDF(version="4.10")
    mdf.append([Signal(values, t, name=name, unit="m/s^2") for name, values in signals.items()])
    mdf.save(str(path), overwrite=True)
    mdf.close()


def library_tdms(path: Path) -> list[np.ndarray]:
    from nptdms import TdmsFile

    tdms = TdmsFile.read(path)
    return [ch[:] for group in tdms.groups() for ch in group.channels()]


def library_mf4(path: Path, names: list[str]) -> list[np.ndarray]:
    from asammdf import MDF

    with MDF(path) as mdf:
        out = []
        for name in names:
            sig = mdf.get(name)
            out += [sig.samples, sig.timestamps]
        return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=float, default=1e7, help="samples in all")
    parser.add_argument("--channels", type=int, default=2, help="channels they are split over")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs (best is kept)")
    args = parser.parse_args(argv)

    import groanlab

    signals = _signals(int(args.samples), args.channels)
    names = list(signals)
    with tempfile.TemporaryDirectory(prefix="groanlab-bench-readers-") as folder:
        cases = {"TDMS": (Path(folder) / "rig.tdms", write_tdms, "npTDMS TdmsFile.read + [:]",
                          library_tdms),
                 "MF4": (Path(folder) / "rig.mf4", write_mf4, "asammdf MDF + get",
                         lambda p: library_mf4(p, names))}
        for label, (path, write, baseline, library) in cases.items():
            write(path, signals)
            size = path.stat().st_size
            print(f"{label}: {int(args.samples):.3g} samples in {args.channels} channels, "
                  f"{size / 2**20:.0f} MB", flush=True)
            ours_s, base_s, rec = side_by_side(lambda p=path: groanlab.read(p),
                                               lambda p=path, f=library: f(p),
                                               repeat=args.repeat)
            theirs = library(path)
            for k, sig in enumerate(rec):  # the same numbers as the library
                assert np.array_equal(sig.values, theirs[k if label == "TDMS" else 2 * k])
            assert sum(s.n for s in rec) == int(args.samples) // args.channels * args.channels
            del rec, theirs
            report(f"read {label}", ours_s, base_s, baseline=baseline, size_bytes=size)
            print(f"read {label}: ratio groanlab / library = {ours_s / base_s:.2f} "
                  "(target <= 2)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
