"""What every one-parameter sweep shares: the per-value jobs and the result's head.

:func:`sweep_jobs` makes the picklable per-value jobs of a sweep (a model's builder, its
friction law and the parameter changes); :class:`ParameterSweep` holds the swept
parameter and the model's name, which every sweep result
(:class:`~groanlab.dynamics.bifurcation.BifurcationDiagram`,
:class:`~groanlab.dynamics.study.ParameterStudy`) begins with.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from groanlab.errors import ParameterError
from groanlab.models.lumped import Model


class SweepValue(NamedTuple):
    """One value of a sweep: the model's builder, friction law and parameter changes."""

    rebuild: Callable
    friction: str
    params: Mapping[str, float]

    def __repr__(self) -> str:  # names the failing value in parallel_map's errors
        return ", ".join(f"{k}={v:g}" for k, v in self.params.items())


def sweep_jobs(model: Model, name: str, values: Sequence[float],
               fixed: Mapping[str, float] | None = None) -> list[SweepValue]:
    """Picklable per-value jobs ``(rebuild, friction, params)`` for a parameter sweep."""
    if model.rebuild is None:
        raise ParameterError(f"model {model.name!r} was not built from parameters; it cannot "
                             "be swept")
    if name not in model.params:
        raise ParameterError(f"model {model.name!r} has no parameter {name!r} (known: "
                             f"{', '.join(model.params)})")
    base = dict(fixed or {})
    return [SweepValue(model.rebuild, model.friction, {**base, name: float(v)}) for v in values]


@dataclass(frozen=True)
class ParameterSweep:
    """The head of a sweep result; subclasses add their settings and ``points``.

    Attributes
    ----------
    param : str
        Swept parameter.
    model : str
        Model name.
    """

    param: str
    model: str

    @property
    def values(self) -> np.ndarray:
        """The swept values (the unit of ``param``), one per point in sweep order."""
        return np.array([p.value for p in self.points], dtype=float)  # type: ignore[attr-defined]
