"""Parameter studies like the student project's: stick-slip features against one parameter.

For each value the model is simulated (:func:`groanlab.simulate`) past a transient and
the engine's features of contact 0 are tabulated: stick-slip frequency (stick onsets per
second), stick fraction, mean stick duration, amplitude (half the peak-to-peak of the
``pad_disp`` channel, or of the first sensor), groan frequency (peak of the
pad-acceleration spectrum), and whether stick-slip happens at all. Values run in parallel
(:func:`groanlab._util.parallel.parallel_map`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from groanlab._util.parallel import parallel_map
from groanlab.dynamics.bifurcation import sweep_jobs
from groanlab.dynamics.sections import highest_frequency_hz
from groanlab.engine.simulate import simulate
from groanlab.errors import GroanlabError

#: Result columns of a study and their units (the one list: table, JSON and plot).
COLUMNS: dict[str, str] = {
    "stick_slip_frequency_hz": "Hz",
    "stick_fraction": "1",
    "mean_stick_s": "s",
    "amplitude": "SI of the amplitude channel",
    "groan_frequency_hz": "Hz",
}


def _one_value(job: tuple, *, duration: float, transient: float, fs: float | None) -> dict:
    rebuild, friction, changes = job
    model = rebuild(dict(changes), friction)
    rate = fs or max(200.0, 20.0 * highest_frequency_hz(model))
    try:
        rec = simulate(model, duration=duration, fs=rate, transient=transient)
    except GroanlabError as exc:
        return {"error": str(exc), **{k: math.nan for k in COLUMNS}, "stick_slip": False,
                "amplitude_channel": None}
    features = rec.meta["simulation"]["features"]
    names = [s.name for s in rec.signals.values() if s.role == "pad_disp"]
    channel = rec[names[0]] if names else next(iter(rec.signals.values()))
    x = channel.values[math.ceil(transient * channel.rate):]
    frequency = features["stick_slip_frequency_hz"]
    fraction = features["stick_fraction"]
    fraction = math.nan if fraction is None else fraction  # no stick-slip
    stick_slip = features["n_stick_phases"] >= 2
    return {"stick_slip_frequency_hz": frequency,
            "stick_fraction": fraction,
            "mean_stick_s": fraction / frequency if stick_slip and frequency > 0 else math.nan,
            "amplitude": 0.5 * float(np.ptp(x)) if x.size else math.nan,
            "amplitude_channel": channel.name, "amplitude_unit": channel.unit,
            "groan_frequency_hz": features["groan_frequency_hz"],
            "stick_slip": bool(stick_slip)}


def parameter_study(model, name: str, values: Sequence[float], *, duration: float = 20.0,
                    transient: float = 10.0, fs: float | None = None, scheduler: Any = None,
                    workers: int | None = None,
                    progress: str | None = "study") -> dict[str, Any]:
    """Stick-slip features of ``model`` against parameter ``name``.

    Parameters
    ----------
    model : Model
        A preset (or a model with a builder).
    name : str
        Parameter to vary, e.g. ``"k1"``.
    values : sequence of float
        Its values.
    duration, transient : float
        Simulated time per value and the part excluded from the features (s).
    fs : float, optional
        Output rate (Hz); default 20 times the highest natural frequency, >= 200 Hz.
    scheduler, workers, progress
        Passed to :func:`groanlab._util.parallel.parallel_map`.

    Returns
    -------
    dict
        ``{"param", "model", "columns": {name: unit}, "points": [{"value", <columns>,
        "stick_slip", "amplitude_channel"}, ...]}``.
    """
    if not (math.isfinite(transient) and 0 <= transient < duration):
        raise GroanlabError(f"study: transient = {transient} s must be >= 0 and < duration "
                            f"= {duration} s")
    values = [float(v) for v in values]
    jobs = sweep_jobs(model, name, values)
    run_one = functools.partial(_one_value, duration=float(duration),
                                transient=float(transient), fs=fs)
    rows = parallel_map(run_one, jobs, scheduler=scheduler, workers=workers, progress=progress)
    return {"param": name, "model": model.name, "duration": duration, "transient": transient,
            "columns": dict(COLUMNS),
            "points": [{"value": v, **row} for v, row in zip(values, rows)]}
