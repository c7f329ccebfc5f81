"""Long-signal analysis: chunked zero-phase filter and chunked Welch against scipy.

    python benchmarks/bench_signal.py [--n 100000000] [--repeat 1]

Generates a rig-like signal of ``--n`` float64 samples (10 kHz: noise, a 15 Hz groan,
an offset and a drift) in a temporary ``.npy`` file, then, side by side in one process
on the same in-memory array, times

- ``groanlab.signal.streaming.sosfiltfilt_chunked`` against ``scipy.signal.sosfiltfilt``
  (Butterworth high-pass, order 4, 2 Hz, as SOS);
- ``groanlab.signal.streaming.welch_chunked`` against ``scipy.signal.welch``
  (Hann, 16384-sample segments, half overlap);

checks that the results agree, and prints the ratios. Peak memory is measured for each
in a fresh process (``VmHWM``, every allocator counted) as the resident memory added
by the call; groanlab reads the input as a memory map (so the input pages it touches
count in its figure), scipy gets it loaded in memory (not counted in its figure).

    python benchmarks/bench_signal.py --stick [--repeat 3]

times stick detection's run-wise helpers on the relative acceleration of a 10 s,
25.6 kHz campaign-bench recording (``bench_campaign.write_recordings``) against the
same computation run by run with numpy (a median, a parabola fit, a fold bin at a
time), checks that both give the same numbers, prints the ratios, and the CPU time
of one ``groanlab.analyze`` of the recording.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _util import peak_rss, report, timed

FS = 10_000.0
NPERSEG = 16384
CUTOFF_HZ = 2.0


def make_file(path: Path, n: int) -> None:
    """Write ``n`` rig-like samples to ``path`` (.npy), block by block."""
    out = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n,))
    rng = np.random.default_rng(3)
    block = 1 << 22
    for start in range(0, n, block):
        t = np.arange(start, min(n, start + block)) / FS
        out[start:start + t.size] = (np.sin(2 * np.pi * 15 * t) + 0.3 + 1e-3 * t
                                     + 0.1 * rng.standard_normal(t.size))
    out.flush()
    del out


SOS = (f"from scipy import signal as sps; "
       f"sos = sps.butter(4, {CUTOFF_HZ}, 'highpass', fs={FS}, output='sos')")


def memory(path: Path) -> dict[str, int]:
    """Peak resident memory added by each call (bytes), each in a fresh process."""
    load = f"import numpy as np; {SOS}; x = np.load({str(path)!r})"
    mapped = f"import numpy as np; {SOS}; x = np.load({str(path)!r}, mmap_mode='r')"
    ours_mod = "from groanlab.signal import streaming"
    cases = {
        "scipy_filter": (load, "y = sps.sosfiltfilt(sos, x)"),
        "ours_filter": (f"{mapped}; {ours_mod}", "y = streaming.sosfiltfilt_chunked(sos, x)"),
        "scipy_welch": (load, f"f, S = sps.welch(x, fs={FS}, nperseg={NPERSEG})"),
        "ours_welch": (f"{mapped}; {ours_mod}",
                       f"f, S = streaming.welch_chunked(x, {FS}, nperseg={NPERSEG})"),
    }
    out = {}
    for name, (setup, code) in cases.items():
        before, after = peak_rss(code, setup=setup)
        out[name] = after - before
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=float, default=1e8, help="samples (default 1e8)")
    parser.add_argument("--repeat", type=int, default=1, help="timed runs, best kept")
    parser.add_argument("--stick", action="store_true",
                        help="stick detection's helpers against run-by-run numpy")
    args = parser.parse_args(argv)
    if args.stick:
        from bench_stick_helpers import stick_rows
        return stick_rows(max(args.repeat, 3))
    n = int(args.n)
    from scipy import signal as sps

    from groanlab.signal import streaming

    sos = sps.butter(4, CUTOFF_HZ, "highpass", fs=FS, output="sos")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "signal.npy"
        make_file(path, n)
        size = n * 8
        print(f"{n:.3g} samples ({size / 2**20:.0f} MB float64), fs {FS:g} Hz", flush=True)
        mem = memory(path)
        x = np.load(path)
        ours_s, ours = timed(lambda: streaming.sosfiltfilt_chunked(sos, x),
                             repeat=args.repeat)
        base_s, base = timed(lambda: sps.sosfiltfilt(sos, x), repeat=args.repeat)
        worst = float(np.max(np.abs(ours - base)) / np.max(np.abs(base)))
        del ours, base
        report("zero-phase high-pass (sosfiltfilt)", ours_s, base_s,
               baseline="scipy.signal.sosfiltfilt", ours_bytes=mem["ours_filter"],
               base_bytes=mem["scipy_filter"], size_bytes=size)
        print(f"  max |difference| / max |scipy| = {worst:.2e}; peak memory / input: "
              f"groanlab {mem['ours_filter'] / size:.2f}x (input pages of the memory map "
              f"included), scipy {mem['scipy_filter'] / size:.2f}x on top of the input",
              flush=True)
        ours_s, (_, s_ours) = timed(lambda: streaming.welch_chunked(x, FS, nperseg=NPERSEG),
                                    repeat=args.repeat)
        base_s, (_, s_base) = timed(lambda: sps.welch(x, fs=FS, nperseg=NPERSEG),
                                    repeat=args.repeat)
        worst = float(np.max(np.abs(s_ours - s_base) / s_base))
        report("Welch PSD", ours_s, base_s, baseline="scipy.signal.welch",
               ours_bytes=mem["ours_welch"], base_bytes=mem["scipy_welch"], size_bytes=size)
        print(f"  max relative PSD difference = {worst:.2e}; peak memory / input: "
              f"groanlab {mem['ours_welch'] / size:.2f}x, scipy "
              f"{mem['scipy_welch'] / size:.2f}x on top of the input", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
