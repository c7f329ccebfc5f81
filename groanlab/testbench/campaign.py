"""A test campaign with a known groan per cell: directions x pressures x temperatures x repeats.

:func:`campaign_cells` describes the matrix (nothing simulated); :func:`write_campaign`
writes it: ``OUT/<direction>/p<pressure>_T<temperature>_run<n>.<csv|mcap|mat>`` (the
pattern ``{direction}/p{pressure}_T{temperature}_run{n}``; pressure in bar and
temperature in °C as written in the names) and ``OUT/campaign_truth.json``.

- Cells with groan run the bench's ``minimal-1dof`` Coulomb design (its own integrator,
  :func:`~groanlab.testbench.generator.generate`), scaled to a stick-slip frequency that
  rises with pressure and falls with temperature, once per cell; each repeat is that run
  through the lab chain (:data:`~groanlab.testbench.matrix.CHAINS` ``lab-24bit``) with
  its own noise at an SNR of 30-40 dB. Cells without groan are band-limited creep
  vibration (:func:`~groanlab.testbench.signals.road_vibration`) through the same chain.
  :data:`NO_GROAN` (a quarter of the cells) says which cells do not groan.
- Formats rotate over the repeats: groanlab CSV, MCAP (batched schema), MATLAB v5. CSV
  and MCAP files also hold brake pressure (Pa), disc temperature (K) and wheel speed
  (rad/s, negative in reverse) channels; MAT files carry no units, so their channels
  are not conditions.
- :data:`BROKEN` recordings are replaced by files no reader accepts (a CSV of prose, a
  truncated MAT file): the campaign must list them as error rows.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from groanlab._util.atomic import atomic_open, atomic_path
from groanlab._util.jsonable import to_jsonable
from groanlab._util.parallel import parallel_map
from groanlab.recording import Recording, Signal
from groanlab.testbench import signals
from groanlab.testbench.chain import ANALOGUE_OVERSAMPLING, measure
from groanlab.testbench.generator import generate
from groanlab.testbench.matrix import CHAINS, DESIGNS, _scaled

DIRECTIONS = ("forward", "reverse")
PRESSURES_BAR = (5, 10, 15, 20, 25)
TEMPERATURES_C = (20, 50, 80, 110)
REPEATS = 5
FORMATS = ("csv", "mcap", "mat")
#: (direction, pressure, temperature) of the cells without groan: the lowest pressure
#: everywhere, and the next one at the hottest disc (10 of 40 cells).
NO_GROAN = frozenset({(d, 5, t) for d in DIRECTIONS for t in TEMPERATURES_C}
                     | {(d, 10, 110) for d in DIRECTIONS})
#: Recordings written broken: (direction, pressure, temperature, run).
BROKEN = frozenset({("forward", 15, 50, 4), ("reverse", 20, 80, 2)})
PATTERN = "{direction}/p{pressure}_T{temperature}_run{n}"
TRUTH_FILE = "campaign_truth.json"


@dataclass(frozen=True)
class Cell:
    """One cell of the campaign: its conditions, whether it groans, and how it is made.

    Attributes
    ----------
    direction : str
        ``forward`` or ``reverse``.
    pressure_bar, temperature_c : int
        As written in the file names.
    groan : bool
        Designed to groan (checked against the bench run's own truth when made).
    target_hz : float
        Stick-slip frequency the design is scaled to (Hz); the run's truth is recorded.
    level_m_s2 : float
        Pad-acceleration RMS aimed at (m/s^2).
    seed : int
        Seed of the cell's noise and vibration.
    """

    direction: str
    pressure_bar: int
    temperature_c: int
    groan: bool
    target_hz: float
    level_m_s2: float
    seed: int

    def stem(self, run: int) -> str:
        return f"{self.direction}/p{self.pressure_bar}_T{self.temperature_c}_run{run}"


def campaign_cells(seed: int = 25, *, pressures=PRESSURES_BAR,
                   temperatures=TEMPERATURES_C, directions=DIRECTIONS) -> list[Cell]:
    """The cells (deterministic from ``seed``): groan frequency 45-110 Hz, rising with
    pressure, falling with temperature, a little higher in reverse."""
    rng = np.random.default_rng(seed)
    cells = []
    for d in directions:
        for p in pressures:
            for t in temperatures:
                target = 40.0 + 2.6 * p - 0.12 * t + (6.0 if d == "reverse" else 0.0)
                cells.append(Cell(d, p, t, (d, p, t) not in NO_GROAN, float(target),
                                  float(4.0 + 0.6 * p), int(rng.integers(2 ** 31))))
    return cells


def _pad_truth(cell: Cell, fs: float, duration: float) -> tuple[np.ndarray, dict]:
    if not cell.groan:
        n = round((duration + 0.05) * fs)
        pad = signals.road_vibration(n, fs, (20.0, 300.0), 0.3 * cell.level_m_s2,
                                     np.random.default_rng(cell.seed))
        return pad, {"groan": False, "stick_slip_frequency_hz": None}
    params, coefficients = _scaled(DESIGNS["1dof-coulomb"], cell.target_hz, cell.level_m_s2)
    run = generate("minimal-1dof", law="coulomb", coefficients=coefficients, params=params,
                   duration=duration + 0.05, fs=fs, transient=max(0.2, 15.0 / cell.target_hz))
    truth = run.truth
    if not truth.groan:
        raise RuntimeError(f"{cell}: the bench run does not groan")
    return run.pad_accel, {"groan": True,
                           "stick_slip_frequency_hz": truth.stick_slip_frequency_hz,
                           "groan_frequency_hz": truth.groan_frequency_hz}


def _condition_signals(cell: Cell, n: int, fs: float,
                       rng) -> list[tuple[str, str, str, np.ndarray]]:
    sign = 1.0 if cell.direction == "forward" else -1.0
    return [("Brake pressure", "Pa", "brake_pressure",
             cell.pressure_bar * 1e5 + rng.normal(0, 500.0, n)),
            ("Disc temperature", "K", "temperature",
             cell.temperature_c + 273.15 + rng.normal(0, 0.2, n)),
            ("Wheel speed", "rad/s", "wheel_speed", sign * (0.4 + rng.normal(0, 0.01, n)))]


def _write_recording(path: Path, fmt: str, pad: np.ndarray, fs: float,
                     extra: list[tuple[str, str, str, np.ndarray]]) -> None:
    from groanlab.io import write

    if fmt == "mat":
        from scipy.io import savemat

        data = {"t": np.arange(pad.size) / fs, "pad_accel": pad}
        data.update({role: values for _, _, role, values in extra})
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            savemat(fh, data, do_compression=False)
        return
    sigs = [Signal("Pad accel X", pad, unit="m/s^2", fs=fs, meta={"role": "pad_accel"})]
    sigs += [Signal(name, v, unit=unit, fs=fs, meta={"role": role})
             for name, unit, role, v in extra]
    rec = Recording(sigs, {"synthetic": True, "made_by": "groanlab.testbench.campaign"})
    if fmt == "mcap":
        write(rec, path, schema="batched")
    else:
        write(rec, path)


def _write_broken(path: Path, run: int) -> None:
    if path.suffix == ".mat":
        with atomic_open(path, "wb") as fh:
            fh.write(b"MATLAB 5.0 MAT-file, written by the test bench; cut short".ljust(128)
                     + b"\x00" * 40)
    else:
        with atomic_open(path, "w", encoding="utf-8") as fh:
            fh.write(f"stop {run}: the logger crashed, nothing was recorded here\n")


def _write_cell(item: tuple[Cell, str, int, float, float]) -> list[dict]:
    cell, folder, repeats, duration, snr_low = item
    chain = CHAINS["lab-24bit"]
    fs_truth = ANALOGUE_OVERSAMPLING * chain.fs
    pad_truth, truth = _pad_truth(cell, fs_truth, duration)
    rng = np.random.default_rng(cell.seed + 1)
    n_keep = round(duration * chain.fs)
    rows = []
    for run in range(1, repeats + 1):
        fmt = FORMATS[(run - 1) % len(FORMATS)]
        snr = round(float(rng.uniform(snr_low, 40.0)), 1)
        peak = float(np.max(np.abs(pad_truth)))
        this = dataclasses.replace(chain, snr_db=snr, full_scale=float(max(5.0, 4 * peak)),
                                   hum_rms_m_s2=0.01 * float(np.std(pad_truth)))
        m = measure(pad_truth, fs_truth, this, seed=int(rng.integers(2 ** 31)))
        pad = m.values[:n_keep]
        path = Path(folder) / f"{cell.stem(run)}.{fmt}"
        path.parent.mkdir(parents=True, exist_ok=True)
        broken = (cell.direction, cell.pressure_bar, cell.temperature_c, run) in BROKEN
        if broken:
            _write_broken(path, run)
        else:
            _write_recording(path, fmt, pad, chain.fs, _condition_signals(cell, n_keep,
                                                                          chain.fs, rng))
        rows.append({"path": path.relative_to(folder).as_posix(), "format": fmt,
                     "direction": cell.direction, "pressure": cell.pressure_bar,
                     "temperature": cell.temperature_c, "n": run, "snr_db": snr,
                     "broken": broken, **truth})
    return rows


def write_campaign(folder: str | Path, cells: list[Cell] | None = None, *,
                   repeats: int = REPEATS, duration_s: float = 0.8, snr_db_min: float = 30.0,
                   workers: int | None = None, progress: str | None = "campaign bench"
                   ) -> Path:
    """Write the campaign's recordings and ``campaign_truth.json`` into ``folder``.

    Parameters
    ----------
    folder : path-like
        Output folder (``<direction>/`` sub-folders).
    cells : list of Cell, optional
        Default :func:`campaign_cells` (2 x 5 x 4 = 40 cells).
    repeats : int
        Recordings per cell (formats rotate CSV, MCAP, MAT).
    duration_s : float
        Record length (s) at 25.6 kHz.
    snr_db_min : float
        Lowest SNR drawn (dB, up to 40).
    workers, progress
        As for :func:`groanlab._util.parallel.parallel_map` (one task per cell).

    Returns
    -------
    Path
        The truth file: ``{"pattern", "cells": [...], "recordings": [...]}``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cells = campaign_cells() if cells is None else cells
    made = parallel_map(_write_cell, [(c, str(folder), repeats, duration_s, snr_db_min)
                                      for c in cells], workers=workers, progress=progress,
                        chunksize=1)
    truth = {"made_by": "groanlab.testbench.campaign (independent of groanlab.engine)",
             "pattern": PATTERN, "fs_hz": CHAINS["lab-24bit"].fs, "duration_s": duration_s,
             "cells": [dataclasses.asdict(c) for c in cells],
             "recordings": [r for rows in made for r in rows]}
    path = folder / TRUTH_FILE
    with atomic_open(path, "w", encoding="utf-8") as fh:
        json.dump(to_jsonable(truth), fh, indent=1, allow_nan=False)
    return path
