"""One classified run: settings, rigid-mode-free coordinates and the period of a run.

Crossing states are classified in coordinates that the dynamics cannot drift along: a
rigid-body mode (the null space of K, as in ``wei-4dof``) moves positions without
changing the motion, so positions are projected onto the range of K.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from groanlab.dynamics.poincare import classify_period
from groanlab.dynamics.sections import Section, SectionRun, section_run
from groanlab.engine.simulate import ATOL, RTOL
from groanlab.models.lumped import Model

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
            "max_period_checked": verdict.max_period_checked,
            "section": run.values[-MAX_REPORTED_POINTS:]}


def period_verdict(model: Model, settings: RunSettings, x0=None) -> dict[str, Any]:
    """Integrate ``model`` with ``settings`` and classify the section (:func:`classify_run`)."""
    run = section_run(model, duration=settings.total, transient=settings.transient,
                      section=settings.section, x0=x0, rtol=settings.rtol, atol=settings.atol)
    return classify_run(model, run, max_period=settings.max_period, atol=settings.atol)
