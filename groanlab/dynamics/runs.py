"""One classified run: its settings and the period verdict of its kept window.

By default (``transient=None``) a run is integrated until settled
(:func:`groanlab.dynamics.settle.settle`); a number fixes the transient instead. The
section defaults to the maxima of ``rel_vel`` (:class:`Section` ``("maxima")``), which
counts the slip peaks and stick humps of an orbit and does not see the drift of a
rigid-body mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groanlab.dynamics.sections import Section
from groanlab.dynamics.settle import MAX_TRANSIENT, SettledRun, fixed, settle, settled_point
from groanlab.engine.simulate import ATOL, RTOL
from groanlab.models.lumped import Model

#: Section values kept per point in the JSON (the last ones).
MAX_REPORTED_POINTS = 256


def default_section() -> Section:
    """The default section: local maxima of ``rel_vel``."""
    return Section("maxima", channel="rel_vel")


@dataclass(frozen=True)
class RunSettings:
    """How each value is integrated and classified (all times in s).

    ``duration`` is the kept window (and the settle test's window length);
    ``transient=None`` integrates until settled (at most ``max_transient``), a number
    fixes it.
    """

    duration: float = 1.0
    transient: float | None = None
    section: Section = field(default_factory=default_section)
    rtol: float = RTOL
    atol: float = ATOL
    max_period: int = 64
    max_transient: float = MAX_TRANSIENT
    min_transient: float = 0.0


def integrate_run(model: Model, settings: RunSettings, x0=None) -> SettledRun:
    """Integrate ``model`` with ``settings``: settled or with a fixed transient."""
    common = dict(duration=settings.duration, section=settings.section, x0=x0,
                  rtol=settings.rtol, atol=settings.atol)
    if settings.transient is None:
        return settle(model, max_period=settings.max_period,
                      min_transient=settings.min_transient,
                      max_transient=settings.max_transient, **common)
    return fixed(model, transient=settings.transient, **common)


def classify_run(run: SettledRun, *, max_period: int = 64) -> dict[str, Any]:
    """Period verdict and section values of one run (a point of the diagram)."""
    point = settled_point(run, max_period)
    point["section"] = np.asarray(run.window.values[-MAX_REPORTED_POINTS:])
    return point


def period_verdict(model: Model, settings: RunSettings, x0=None) -> dict[str, Any]:
    """Integrate ``model`` with ``settings`` and classify the kept window."""
    return classify_run(integrate_run(model, settings, x0), max_period=settings.max_period)
