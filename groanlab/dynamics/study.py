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
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from groanlab._util.parallel import parallel_map
from groanlab.dynamics.sections import highest_frequency_hz
from groanlab.dynamics.sweep import ParameterSweep, sweep_jobs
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


@dataclass(frozen=True)
class StudyPoint:
    """The features of one value of a parameter study.

    Attributes
    ----------
    value : float
        Value of the studied parameter (its unit).
    stick_slip_frequency_hz : float
        Stick onsets per second (Hz).
    stick_fraction : float
        Fraction of time stuck (1; NaN without stick-slip).
    mean_stick_s : float
        Mean stick duration (s; NaN without stick-slip).
    amplitude : float
        Half the peak-to-peak of ``amplitude_channel`` after the transient (its unit).
    groan_frequency_hz : float
        Peak of the pad-acceleration spectrum (Hz).
    stick_slip : bool
        At least two stick phases.
    amplitude_channel, amplitude_unit : str or None
        The channel the amplitude is of and its unit (None when the run failed).
    error : str or None
        Why the run failed (its features are then NaN).
    """

    value: float
    stick_slip_frequency_hz: float
    stick_fraction: float
    mean_stick_s: float
    amplitude: float
    groan_frequency_hz: float
    stick_slip: bool
    amplitude_channel: str | None
    amplitude_unit: str | None = None
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name (``error`` and ``amplitude_unit`` only when
        set)."""
        out = asdict(self)
        for key in ("error", "amplitude_unit"):
            if out[key] is None:
                del out[key]
        return out


@dataclass(frozen=True)
class ParameterStudy(ParameterSweep):
    """Stick-slip features against one parameter (:func:`parameter_study`).

    ``param`` and ``model`` as :class:`~groanlab.dynamics.sweep.ParameterSweep`.

    Attributes
    ----------
    duration, transient : float
        Simulated time per value and the part excluded from the features (s).
    points : tuple of StudyPoint
        In the order of the values.
    """

    duration: float
    transient: float
    points: tuple[StudyPoint, ...]

    def column(self, name: str) -> np.ndarray:
        """One feature (a key of :data:`COLUMNS`) over the values, as floats."""
        if name not in COLUMNS:
            raise GroanlabError(f"study: no column {name!r} (known: {', '.join(COLUMNS)})")
        return np.array([getattr(p, name) for p in self.points], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``groanlab study``: ``{"param", "model", "duration", "transient",
        "columns": {name: unit}, "points": [{"value", <columns>, "stick_slip",
        "amplitude_channel", ...}, ...]}``."""
        return {"param": self.param, "model": self.model, "duration": self.duration,
                "transient": self.transient, "columns": dict(COLUMNS),
                "points": [p.to_dict() for p in self.points]}


def _one_value(job: tuple, *, name: str, duration: float, transient: float,
               fs: float | None) -> StudyPoint:
    rebuild, friction, changes = job
    value = float(changes[name])
    model = rebuild(dict(changes), friction)
    rate = fs or max(200.0, 20.0 * highest_frequency_hz(model))
    try:
        rec = simulate(model, duration=duration, fs=rate, transient=transient)
    except GroanlabError as exc:
        return StudyPoint(value, math.nan, math.nan, math.nan, math.nan, math.nan, False,
                          None, error=str(exc))
    features = rec.meta["simulation"]["features"]
    names = [s.name for s in rec.signals.values() if s.role == "pad_disp"]
    channel = rec[names[0]] if names else next(iter(rec.signals.values()))
    x = channel.values[math.ceil(transient * channel.rate):]
    frequency = features["stick_slip_frequency_hz"]
    fraction = features["stick_fraction"]
    fraction = math.nan if fraction is None else fraction  # no stick-slip
    stick_slip = features["n_stick_phases"] >= 2
    return StudyPoint(value, frequency, fraction,
                      fraction / frequency if stick_slip and frequency > 0 else math.nan,
                      0.5 * float(np.ptp(x)) if x.size else math.nan,
                      features["groan_frequency_hz"], bool(stick_slip), channel.name,
                      channel.unit)


def parameter_study(model, name: str, values: Sequence[float], *, duration: float = 20.0,
                    transient: float = 10.0, fs: float | None = None, scheduler: Any = None,
                    workers: int | None = None,
                    progress: str | None = "study") -> ParameterStudy:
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
    ParameterStudy
        One :class:`StudyPoint` per value, in order.
    """
    if not (math.isfinite(transient) and 0 <= transient < duration):
        raise GroanlabError(f"study: transient = {transient} s must be >= 0 and < duration "
                            f"= {duration} s")
    values = [float(v) for v in values]
    jobs = sweep_jobs(model, name, values)
    run_one = functools.partial(_one_value, name=name, duration=float(duration),
                                transient=float(transient), fs=fs)
    rows = parallel_map(run_one, jobs, scheduler=scheduler, workers=workers, progress=progress)
    return ParameterStudy(name, model.name, float(duration), float(transient), tuple(rows))
