"""CSV reading: groanlab's reader (pyarrow engine) against ``pandas.read_csv`` (C engine).

    python benchmarks/bench_csv.py [--mb 300] [--repeat 2]

Generates a rig-like CSV of about ``--mb`` MB in a temporary folder (a ``t [s]``
column at 10 kHz and four channels with units in the header, 9 significant digits),
then, side by side in one process (runs alternating, best of ``--repeat``), times

- ``groanlab.io.csv.read(path)``: layout sniffing, pyarrow parse, unit conversion,
  time-base and value checks, Signals;
- ``pandas.read_csv(path)``: the default (C) engine, parse only;

and prints the ratio; for reference also ``pandas.read_csv(engine="pyarrow")`` and
groanlab's own reader with its pandas fallback engine. Peak memory is measured for
each in a fresh process (``VmHWM``, every allocator counted, pyarrow's pool included),
as the extra resident memory over the imports.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _util import peak_rss, report, side_by_side

FS = 10_000.0
HEADER = ["t [s]", "Pad accel X [m/s^2]", "Disc accel X [m/s^2]", "friction force [N]",
          "brake pressure [bar]"]
BYTES_PER_ROW = 53  # of the generated text at 242 MB (measured 53.2); sizes the file only


def make_file(path: Path, megabytes: float) -> int:
    """Write the benchmark CSV with pyarrow (fast) and return its size in bytes."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    n = int(megabytes * 2**20 / BYTES_PER_ROW)
    rng = np.random.default_rng(7)
    t = np.arange(n) / FS
    cols = [np.round(t, 6),
            np.round(np.sin(2 * np.pi * 80 * t) + 0.05 * rng.standard_normal(n), 9),
            np.round(0.5 * np.cos(2 * np.pi * 80 * t) + 0.05 * rng.standard_normal(n), 9),
            np.round(300 + 20 * np.sin(2 * np.pi * 80 * t), 6),
            np.round(2.0 + 0.01 * rng.standard_normal(n), 6)]
    table = pa.table(dict(zip(HEADER, cols, strict=True)))
    pacsv.write_csv(table, path, write_options=pacsv.WriteOptions(quoting_style="none"))
    return path.stat().st_size


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=300.0, help="file size (MB)")
    parser.add_argument("--repeat", type=int, default=2, help="timed runs (best is kept)")
    args = parser.parse_args(argv)

    import pandas as pd

    from groanlab.io import csv as csv_format

    with tempfile.TemporaryDirectory(prefix="groanlab-bench-csv-") as folder:
        path = Path(folder) / "rig.csv"
        size = make_file(path, args.mb)
        print(f"file: {size / 2**20:.0f} MB, {len(HEADER)} columns", flush=True)
        ours_s, base_s, rec = side_by_side(lambda: csv_format.read(path),
                                           lambda: pd.read_csv(path), repeat=args.repeat)
        df = pd.read_csv(path)
        # same numbers as pandas, in SI (bar -> Pa)
        assert rec["Pad accel X"].n == len(df)
        assert np.array_equal(rec["Pad accel X"].values, df["Pad accel X [m/s^2]"].to_numpy())
        assert np.allclose(rec["brake pressure"].values, df["brake pressure [bar]"] * 1e5)
        del rec, df
        setup = "import pandas as pd\nfrom groanlab.io import csv as csv_format\n"
        ours_mem = peak_rss(f"rec = csv_format.read({str(path)!r})", setup=setup)
        base_mem = peak_rss(f"df = pd.read_csv({str(path)!r})", setup=setup)
        report("read CSV", ours_s, base_s, baseline="pandas.read_csv (C engine)",
               ours_bytes=ours_mem[1] - ours_mem[0], base_bytes=base_mem[1] - base_mem[0],
               size_bytes=size)
        ours2_s, arrow_s, _ = side_by_side(lambda: csv_format.read(path),
                                           lambda: pd.read_csv(path, engine="pyarrow"),
                                           repeat=args.repeat)
        report("read CSV (for reference)", ours2_s, arrow_s,
               baseline="pandas.read_csv(engine='pyarrow')")
        ours3_s, fallback_s, _ = side_by_side(lambda: csv_format.read(path),
                                              lambda: csv_format.read(path, engine="pandas"),
                                              repeat=args.repeat)
        report("read CSV, groanlab engines", ours3_s, fallback_s,
               baseline="groanlab engine='pandas'")
    return 0


if __name__ == "__main__":
    sys.exit(main())
