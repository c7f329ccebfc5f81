"""Bifurcation diagrams: sweep one parameter, cut each trajectory with a Poincaré section.

For every value of the swept parameter the model is integrated past a transient, the
section points are recorded (:mod:`groanlab.dynamics.sections`) and classified as
period n or aperiodic (:func:`groanlab.dynamics.poincare.classify_period`).

- ``mode="restart"``: every value starts from the same initial state (default at rest);
  values are independent and run in parallel (:func:`groanlab.parallel.parallel_map`:
  local processes or a Dask cluster).
- ``mode="continuation"``: each value starts from the previous value's end state
  (follows one attractor branch, shows hysteresis); values run one after the other.

"Period" counts section points per orbit: with the default section (rel_vel rising
through the sliding speed) a period-2 orbit crosses twice per period; with
``Section("maxima")`` of rel_vel it counts the maxima per period, which is how Wei et
al. read their diagram (a slip peak and a stick hump alternate: "2T").

Crossing states are classified in coordinates that the dynamics cannot drift along: a
rigid-body mode (the null space of K, as in ``wei-4dof``) moves positions without
changing the motion, so positions are projected onto the range of K.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from groanlab.dynamics.poincare import classify_period
from groanlab.dynamics.sections import Section, SectionRun, section_run
from groanlab.engine.simulate import ATOL, RTOL
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model
from groanlab.parallel import parallel_map
from groanlab.progress import bar

#: Section values kept per point in the JSON (the last ones).
MAX_REPORTED_POINTS = 256
#: Absolute period tolerance in units of the integrator's atol (SI state units).
PERIOD_ATOL_FACTOR = 1000.0


@dataclass(frozen=True)
class RunSettings:
    """How each value is integrated and classified (all times in s)."""

    duration: float = 1.0
    transient: float = 1.0
    section: Section = field(default_factory=Section)
    rtol: float = RTOL
    atol: float = ATOL
    max_period: int = 64

    @property
    def total(self) -> float:
        """Integrated time per value: transient + recorded duration (s)."""
        return self.transient + self.duration


def invariant_coordinates(model: Model, states: np.ndarray) -> np.ndarray:
    """States ``[q, q']`` with q projected onto the range of K (rigid-body modes removed)."""
    n = model.n_dof
    if states.shape[1] != 2 * n:
        return states
    U = scipy.linalg.orth(model.K) if np.any(model.K) else np.zeros((n, 0))
    return np.column_stack([states[:, :n] @ U, states[:, n:]])


def classify_run(model: Model, run: SectionRun, *, max_period: int = 64,
                 atol: float = ATOL) -> dict[str, Any]:
    """Period verdict and section values of one run (a point of the diagram).

    ``atol`` is the integrator's absolute tolerance; section coordinates closer than
    ``PERIOD_ATOL_FACTOR * atol`` count as equal.
    """
    verdict = classify_period(invariant_coordinates(model, run.states), max_period=max_period,
                              atol=PERIOD_ATOL_FACTOR * atol)
    return {"period": verdict.period, "aperiodic": verdict.aperiodic,
            "n_section_points": verdict.n_points,
            "section": run.values[-MAX_REPORTED_POINTS:]}


def _model_for(rebuild: Callable, friction: str, changes: Mapping[str, float]) -> Model:
    return rebuild(dict(changes), friction)


def _one_value(job: tuple, *, settings: RunSettings, x0) -> dict[str, Any]:
    rebuild, friction, changes = job
    model = _model_for(rebuild, friction, changes)
    run = section_run(model, duration=settings.total, transient=settings.transient,
                      section=settings.section, x0=x0, rtol=settings.rtol, atol=settings.atol)
    point = classify_run(model, run, max_period=settings.max_period, atol=settings.atol)
    point["final_state"] = run.final_state
    point["channel"] = run.channel
    return point


def sweep_jobs(model: Model, name: str, values: Sequence[float],
               fixed: Mapping[str, float] | None = None) -> list[tuple]:
    """Picklable per-value jobs ``(rebuild, friction, params)`` for a parameter sweep."""
    if model.rebuild is None:
        raise ParameterError(f"model {model.name!r} was not built from parameters; it cannot "
                             "be swept")
    if name not in model.params:
        raise ParameterError(f"model {model.name!r} has no parameter {name!r} (known: "
                             f"{', '.join(model.params)})")
    base = dict(fixed or {})
    return [(model.rebuild, model.friction, {**base, name: float(v)}) for v in values]


def bifurcation(model: Model, name: str, values: Sequence[float], *,
                settings: RunSettings | None = None, mode: str = "restart", x0=None,
                scheduler: Any = None, workers: int | None = None,
                progress: str | None = "bifurcation") -> dict[str, Any]:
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
    scheduler, workers, progress
        Passed to :func:`groanlab.parallel.parallel_map` (restart mode).

    Returns
    -------
    dict
        ``{"param": name, "model": ..., "mode": ..., "settings": {...}, "points":
        [{"value", "period", "aperiodic", "n_section_points", "section"}, ...]}``
        (DESIGN.md "Contracts"), ``section`` being the report channel at the section.
    """
    settings = settings or RunSettings()
    if mode not in ("restart", "continuation"):
        raise ParameterError(f"mode must be 'restart' or 'continuation', got {mode!r}")
    values = [float(v) for v in values]
    jobs = sweep_jobs(model, name, values)
    run_one = functools.partial(_one_value, settings=settings, x0=x0)
    if mode == "restart":
        points = parallel_map(run_one, jobs, scheduler=scheduler, workers=workers,
                              progress=progress)
    else:
        points, state = [], x0
        with bar(len(jobs), progress) as progress_bar:
            for job in jobs:
                point = _one_value(job, settings=settings, x0=state)
                state = point["final_state"]
                points.append(point)
                progress_bar.update(1)
    for value, point in zip(values, points):
        point["value"] = value
        point.pop("final_state")
    channel = points[0].pop("channel") if points else None
    for point in points[1:]:
        point.pop("channel")
    return {"param": name, "model": model.name, "mode": mode, "channel": channel,
            "settings": settings_dict(settings),
            "points": [{"value": p["value"], **{k: v for k, v in p.items() if k != "value"}}
                       for p in points]}


def settings_dict(settings: RunSettings) -> dict[str, Any]:
    """JSON form of :class:`RunSettings`."""
    s = settings.section
    return {"duration": settings.duration, "transient": settings.transient,
            "rtol": settings.rtol, "atol": settings.atol, "max_period": settings.max_period,
            "section": {"kind": s.kind, "channel": s.channel, "level": s.level,
                        "direction": s.direction,
                        "normal": None if s.normal is None else list(s.normal)}}
