"""Generate the corpus of bad inputs (issue 10), deterministically.

    python tests/data/bad/make_corpus.py OUT_DIR

writes every case into ``OUT_DIR`` and prints the manifest. The tests call
:func:`make_corpus` from a session fixture into a temporary folder, so the corpus is
never stale. Broken real files from ``shared/datasets/real-mcap`` are listed by
:func:`shared_cases` (not copied: they keep their own licences there).

Each case says what a reading verb must do with it:

- ``"error"``: exit code 2 and one ``error: ...`` line naming the file;
- ``"warn"``: exit code 0 with at least one ``warning: ...`` line (recovered or
  reported), unless a verb fails for its own reason (then as ``"error"``);
- ``"ok"``: a valid but unusual file (decimal commas, hostile channel names ...):
  exit code 0, or 2 from a verb that cannot use it.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io

SHARED = Path(__file__).resolve().parents[3].parent / "shared" / "datasets"


@dataclass(frozen=True)
class Case:
    """One corpus entry: file name, expected outcome and what it exercises."""

    name: str
    expect: str  # "error", "warn" or "ok"
    what: str


def _rows(t: np.ndarray, *cols: np.ndarray) -> str:
    return "".join(",".join(f"{v:.10g}" for v in row) + "\n" for row in zip(t, *cols,
                                                                             strict=True))


def _signal(n: int, fs: float = 1000.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / fs
    return t, np.sin(2 * np.pi * 37.0 * t)


def _text_cases() -> dict[Case, str]:
    t, x = _signal(200)
    header = "t [s],Pad accel X [m/s^2]\n"
    good = header + _rows(t, x)
    lines = good.splitlines(keepends=True)

    def with_lines(changes: dict[int, str]) -> str:
        return "".join(changes.get(i, ln) for i, ln in enumerate(lines))

    nan_inf = x.copy()
    nan_inf[50:60] = np.nan
    nan_inf[120:125] = np.inf
    clipped = np.clip(3 * x, -2.0, 2.0)
    t_dup = t.copy()
    t_dup[100] = t_dup[99]
    t_gap = np.concatenate([t[:100], t[100:] + 0.5])
    t_swap = t.copy()
    t_swap[[80, 81]] = t_swap[[81, 80]]
    t_reset = np.concatenate([t[:100], t[:100]])
    return {
        Case("ragged_row.csv", "warn", "a row with a missing field"): with_lines(
            {40: "0.039\n"}),
        Case("truncated_last_line.csv", "warn", "last line cut by a logger crash"):
            "".join(lines[:-1]) + lines[-1][:4],
        Case("text_in_numeric.csv", "error", "'n/a?' in a numeric column"): with_lines(
            {77: "0.076,n/a?\n"}),
        Case("decimal_commas.csv", "ok", "';' delimiter with decimal commas"):
            "t [s];Pad accel X [m/s^2]\n" + _rows(t, x).replace(",", ";").replace(".", ","),
        Case("duplicated_timestamps.csv", "warn", "one timestamp twice"):
            header + _rows(t_dup, x),
        Case("time_reset.csv", "error", "time jumps back (two runs concatenated)"):
            header + _rows(t_reset, np.concatenate([x[:100], x[:100]])),
        Case("rows_swapped.csv", "warn", "two rows out of order (sortable)"):
            header + _rows(t_swap, x),
        Case("gap.csv", "warn", "0.5 s without samples"): header + _rows(t_gap, x),
        Case("nan_inf_runs.csv", "warn", "a NaN run and an inf run"):
            header + _rows(t, nan_inf),
        Case("constant_channel.csv", "warn", "a channel that never changes"):
            header + _rows(t, np.full(t.size, 0.25)),
        Case("clipped_channel.csv", "warn", "a sensor saturating at +-2 m/s^2"):
            header + _rows(t, clipped),
        Case("too_short.csv", "ok", "three samples, far too short for any filter"):
            header + _rows(t[:3], x[:3]),
        Case("script_channel.csv", "ok", "channel named <script>alert(1)</script>"):
            "t [s],<script>alert(1)</script> [m/s^2],../../x [N]\n" + _rows(t, x, 2 * x),
        Case("control_chars.csv", "ok", "terminal escape sequences in a channel name"):
            't [s],"bell\x07\x1b[2J"\n' + _rows(t, x),
        Case("header_only.csv", "error", "a header and no data"): header,
        Case("no_time_column.csv", "error", "no time column and no rate"):
            "a,b\n" + _rows(x, x),
        Case("bad_time_unit.csv", "error", "time column in kg"):
            "t [kg],a\n" + _rows(t, x),
        Case("comments_only.csv", "error", "nothing but comments"): "# a\n# b\n",
        Case("wrong_suffix.mcap", "warn", "a CSV named .mcap"): good,
    }


def make_corpus(out: Path) -> dict[str, Case]:
    """Write every generated case into ``out``; returns file name -> Case.

    ``missing.csv`` is listed but deliberately not created.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cases: dict[str, Case] = {}
    for case, text in _text_cases().items():
        (out / case.name).write_text(text, encoding="utf-8")
        cases[case.name] = case
    rng = np.random.default_rng(20261214)

    def add(case: Case, data: bytes | None = None) -> None:
        if data is not None:
            (out / case.name).write_bytes(data)
        cases[case.name] = case

    add(Case("empty.csv", "error", "zero bytes"), b"")
    add(Case("garbage.bin", "error", "random bytes, no suffix known"),
        rng.integers(0, 256, 4096, dtype=np.uint8).tobytes())
    add(Case("garbage.csv", "error", "random bytes named .csv"),
        rng.integers(0, 256, 4096, dtype=np.uint8).tobytes())
    add(Case("garbage.mat", "error", "MATLAB header, then garbage"),
        b"MATLAB 5.0 MAT-file, Platform: GLNXA64".ljust(116) + b"\x00" * 12
        + rng.integers(0, 256, 2048, dtype=np.uint8).tobytes())
    t, x = _signal(300)
    scipy.io.savemat(out / "good.mat", {"t": t, "pad_accel": x})
    whole = (out / "good.mat").read_bytes()
    (out / "good.mat").unlink()
    add(Case("truncated.mat", "error", "a MAT file cut short"), whole[: len(whole) // 2])
    add(Case("mat_named.csv", "warn", "a MAT file named .csv"), whole)
    flipped = bytearray(whole)
    flipped[176] = 233  # type code of the first data element (scipy 1.17 segfaulted)
    add(Case("mat_bad_type.mat", "error", "a MAT element with an invalid type code"),
        bytes(flipped))
    scipy.io.savemat(out / "no_time.mat", {"x": x, "label": "rig"})
    cases["no_time.mat"] = Case("no_time.mat", "error", "no time vector, no rate")
    _add_truncated_mcap(out, cases)
    _add_daq(out, add)
    (out / "a_directory.csv").mkdir(exist_ok=True)
    cases["a_directory.csv"] = Case("a_directory.csv", "error", "a directory, not a file")
    (out / "missing.csv").unlink(missing_ok=True)
    cases["missing.csv"] = Case("missing.csv", "error", "no such file")
    return cases


def _add_truncated_mcap(out: Path, cases: dict[str, Case]) -> None:
    """A groanlab-written MCAP cut mid-chunk (when the MCAP writer exists)."""
    from groanlab.io import FORMATS
    from groanlab.recording import Recording, Signal

    if "mcap" not in FORMATS or not hasattr(FORMATS["mcap"], "write"):
        return
    _, x = _signal(20000, fs=10000.0)
    rec = Recording([Signal("Pad accel X", x, "m/s^2", fs=10000.0)], {"start_ns": 10**18})
    full = out / "full.mcap"
    FORMATS["mcap"].write(rec, full, batch_samples=500, chunk_size=16384, compression="none")
    data = full.read_bytes()
    full.unlink()
    (out / "truncated.mcap").write_bytes(data[: int(len(data) * 0.6)])
    cases["truncated.mcap"] = Case("truncated.mcap", "warn", "an MCAP cut mid-chunk")


def _add_daq(out: Path, add) -> None:
    """Damaged TDMS, MDF 4, UFF, LVM, WAV and HDF5 files (``daq_cases.py`` beside this)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("daq_cases", Path(__file__).with_name(
        "daq_cases.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.add_daq_cases(out, lambda name, expect, what, data: add(Case(name, expect, what),
                                                                   data))


def shared_cases() -> dict[Path, Case]:
    """The broken real MCAP files of ``shared/datasets/real-mcap`` that exist here."""
    folder = SHARED / "real-mcap"
    known = {
        "keelson__klog_2024-05-15.mcap": "line endings rewritten: invalid magic",
        "rosbag2__rosbag2_tests_resources_mcap_wrong_rmw_test_wrong_rmw_test_0.mcap":
            "message encoding 'wrong_format'",
        "plotjuggler__data_tamer_test_sample_0_7.mcap": "custom 'data_tamer' encoding",
    }
    return {folder / name: Case(name, "error", what) for name, what in known.items()
            if (folder / name).is_file()}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Write the bad-input corpus into DIR and "
                                     "list what each file exercises.")
    parser.add_argument("dir", nargs="?", type=Path, default=Path.cwd() / "bad-corpus",
                        help="output folder (default: ./bad-corpus)")
    for name, case in make_corpus(parser.parse_args().dir).items():
        print(f"{case.expect:5}  {name:28}  {case.what}")
