"""Bifurcation diagrams: sweep one parameter, cut each trajectory with a Poincaré section.

For every value of the swept parameter the model is integrated until settled (or past a
fixed transient), the section points of the kept window are recorded and classified as
period n, aperiodic or still settling (:mod:`groanlab.dynamics.settle`).

- ``mode="restart"``: every value starts from the same initial state (default at rest);
  values are independent and run in parallel (:func:`groanlab._util.parallel.parallel_map`:
  local processes or a Dask cluster).
- ``mode="continuation"``: each value starts from the previous value's end state
  (follows one attractor branch, shows hysteresis); values run one after the other.

"Period" counts section points per orbit: with the default section (the local maxima
of rel_vel) it counts the maxima per period, which is how Wei et al. read their diagram
(a slip peak and a stick hump alternate: "2T"); with a crossing section (rel_vel rising
through the sliding speed) a period-2 orbit may cross once per period.

Classification: :func:`groanlab.dynamics.runs.classify_run`. The result is a
:class:`BifurcationDiagram` of :class:`BifurcationPoint` (``to_dict()``: the JSON of
``groanlab bifurcation``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab._util.parallel import parallel_map
from groanlab._util.progress import bar
from groanlab.dynamics.convergence import PeriodCheck, check_period
from groanlab.dynamics.runs import RunSettings, classify_run, integrate_run
from groanlab.dynamics.sweep import ParameterSweep, sweep_jobs
from groanlab.engine import kernel
from groanlab.engine.arrays import model_arrays
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model


@dataclass(frozen=True)
class BifurcationPoint:
    """One value of the swept parameter and the verdict of its kept window.

    Attributes
    ----------
    value : float
        Value of the swept parameter (its unit).
    status : str
        ``"periodic"``, ``"equilibrium"``, ``"aperiodic"`` or ``"still settling"``.
    period : int or None
        Section points per orbit (1 for an equilibrium; None when aperiodic or settling).
    n_section_points, max_period_checked : int
        Section points of the kept window; the longest period they can test.
    tolerance : float
        Period tolerance (unit of the channel).
    transient : float
        Time integrated before the kept window (s).
    section : array
        Channel at the section points of the kept window (its last ones, SI).
    notes : tuple of str
    convergence : PeriodCheck or None
        :func:`groanlab.dynamics.convergence.check_period`'s result, when asked for.
    """

    value: float
    status: str
    period: int | None
    n_section_points: int
    max_period_checked: int
    tolerance: float
    transient: float
    section: np.ndarray
    notes: tuple[str, ...] = ()
    convergence: PeriodCheck | None = None

    @property
    def aperiodic(self) -> bool:
        """Settled, with no period up to the checked one."""
        return self.status == "aperiodic"

    @property
    def settling(self) -> bool:
        """Successive windows never agreed within the longest transient."""
        return self.status == "still settling"

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``section`` as a list; ``convergence`` only when computed)."""
        out = {"value": self.value, "status": self.status, "period": self.period,
               "aperiodic": self.aperiodic, "settling": self.settling,
               "n_section_points": self.n_section_points,
               "max_period_checked": self.max_period_checked, "tolerance": self.tolerance,
               "transient": self.transient, "notes": list(self.notes),
               "section": np.asarray(self.section, dtype=float).tolist()}
        if self.convergence is not None:
            out["convergence"] = self.convergence.to_dict()
        return out


@dataclass(frozen=True)
class BifurcationDiagram(ParameterSweep):
    """A sweep of one parameter: how it was run and one :class:`BifurcationPoint` per value.

    ``param`` and ``model`` as :class:`~groanlab.dynamics.sweep.ParameterSweep`.

    Attributes
    ----------
    mode : str
        ``"restart"`` or ``"continuation"``.
    channel : str or None
        Reported channel of the section values.
    settings : RunSettings
    points : tuple of BifurcationPoint
        In sweep order.
    """

    mode: str
    channel: str | None
    settings: RunSettings
    points: tuple[BifurcationPoint, ...]

    @property
    def periods(self) -> dict[float, int | None]:
        """``{value: period}`` of every point."""
        return {p.value: p.period for p in self.points}

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``groanlab bifurcation`` (docs/design.md "JSON shapes")."""
        return {"param": self.param, "model": self.model, "mode": self.mode,
                "channel": self.channel, "settings": settings_dict(self.settings),
                "points": [p.to_dict() for p in self.points]}


def _point(value: float, raw: Mapping[str, Any]) -> BifurcationPoint:
    return BifurcationPoint(value, raw["status"], raw["period"], int(raw["n_section_points"]),
                            int(raw["max_period_checked"]), float(raw["tolerance"]),
                            float(raw["transient"]), np.asarray(raw["section"], dtype=float),
                            tuple(raw.get("notes", ())), raw.get("convergence"))


def _model_for(rebuild: Callable, friction: str, changes: Mapping[str, float]) -> Model:
    return rebuild(dict(changes), friction)


def _one_value(job: tuple, *, settings: RunSettings, x0,
               check_convergence: bool = False) -> dict[str, Any]:
    rebuild, friction, changes = job
    model = _model_for(rebuild, friction, changes)
    run = integrate_run(model, settings, x0)
    point = classify_run(run, max_period=settings.max_period)
    if check_convergence:
        point["convergence"] = check_period(model, settings, x0=x0, base=point)
    point["final_state"] = run.window.final_state
    point["channel"] = run.window.channel
    return point


def bifurcation(model: Model, name: str, values: Sequence[float], *,
                settings: RunSettings | None = None, mode: str = "restart", x0=None,
                check_convergence: bool = False, scheduler: Any = None, workers: int | None = None,
                progress: str | None = "bifurcation") -> BifurcationDiagram:
    """Bifurcation diagram of ``model`` over parameter ``name``.

    Parameters
    ----------
    model : Model
        A preset (or any model with a builder); other parameters stay as in ``model``.
    name : str
        Swept parameter (e.g. ``"F_N"``).
    values : sequence of float
        Parameter values, in sweep order.
    settings : RunSettings, optional
        Transient, recorded duration, section, tolerances.
    mode : {"restart", "continuation"}
        Fixed initial state per value, or continue from the previous end state.
    x0 : array (2n,), optional
        Initial state (restart: of every value; continuation: of the first).
    check_convergence : bool
        Re-run every value with a longer transient, tighter tolerances and less
        smoothing (:func:`groanlab.dynamics.convergence.check_period`); each point's
        ``convergence`` is the :class:`~groanlab.dynamics.convergence.PeriodCheck`.
    scheduler, workers, progress
        Passed to :func:`groanlab._util.parallel.parallel_map` (restart mode).

    Returns
    -------
    BifurcationDiagram
        ``to_dict()`` is ``{"param": name, "model": ..., "mode": ..., "channel": ...,
        "settings": {...}, "points": [{"value", "status", "period", "aperiodic",
        "settling", "n_section_points", "max_period_checked", "tolerance", "transient",
        "notes", "section"}, ...]}``.
    """
    settings = settings or RunSettings()
    if mode not in ("restart", "continuation"):
        raise ParameterError(f"mode must be 'restart' or 'continuation', got {mode!r}")
    values = [float(v) for v in values]
    jobs = sweep_jobs(model, name, values)
    run_one = kernel.for_sweep(functools.partial(_one_value, settings=settings, x0=x0,
                                                 check_convergence=check_convergence),
                               model_arrays(model), len(jobs))
    if mode == "restart":
        points = parallel_map(run_one, jobs, scheduler=scheduler, workers=workers,
                              progress=progress)
    else:
        points, state = [], x0
        with bar(len(jobs), progress) as progress_bar:
            for job in jobs:
                point = run_one(job, x0=state)
                state = point["final_state"]
                points.append(point)
                progress_bar.update(1)
    channel = points[0]["channel"] if points else None
    return BifurcationDiagram(name, model.name, mode, channel, settings,
                              tuple(_point(v, p) for v, p in zip(values, points)))


def settings_dict(settings: RunSettings) -> dict[str, Any]:
    """JSON form of :class:`RunSettings`."""
    s = settings.section
    transient = "settled" if settings.transient is None else settings.transient
    return {"duration": settings.duration, "transient": transient,
            "max_transient": settings.max_transient,
            "rtol": settings.rtol, "atol": settings.atol, "max_period": settings.max_period,
            "section": {"kind": s.kind, "channel": s.channel, "level": s.level,
                        "direction": s.direction,
                        "normal": None if s.normal is None else list(s.normal)}}
