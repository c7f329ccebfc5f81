"""The result of a fit: each parameter with its 1-σ and what the data say about it.

:class:`FitResult` is what :func:`groanlab.validate.calibrate.fit` returns;
:meth:`FitResult.to_dict` is the JSON of ``groanlab fit --json`` (schema in
``docs/validation-spec.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from groanlab.validate.profile import Slice
from groanlab.validate.spec import ValidationSpec


@dataclass(frozen=True)
class FittedParameter:
    """One fitted parameter: value, 1-σ, bounds and what the data say about it.

    Attributes
    ----------
    name : str
        Model parameter or combination.
    value, start, lower, upper : float
        Optimum, start and bounds (the parameter's unit, SI).
    uncertainty : float
        1-σ along its profile (or slice): the bootstrap over segments and metrics
        (inf when not identifiable).
    identifiable : bool
        Whether the data determine it (slice not flat, Jacobian direction seen).
    at_bound : bool
        The optimum lies within BOUND_SHARE of the range from a bound.
    profile : Slice
        The cost along the parameter through the optimum.
    """

    name: str
    value: float
    uncertainty: float
    start: float
    lower: float
    upper: float
    identifiable: bool
    at_bound: bool
    profile: Slice

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (SI)."""
        return {"value": self.value, "uncertainty": self.uncertainty, "start": self.start,
                "lower": self.lower, "upper": self.upper, "identifiable": self.identifiable,
                "at_bound": self.at_bound, "profile": self.profile.to_dict()}


@dataclass(frozen=True)
class FitResult:
    """The outcome of :func:`fit`.

    Attributes
    ----------
    params : dict
        Name -> :class:`FittedParameter`, in the order asked.
    model_params : dict
        The physical parameters to set (combinations resolved).
    cost, cost_at_start : float
        ``sum (d_i / tol_i)²`` at the optimum and at the start.
    metrics : tuple of str
        The metrics of the cost; ``residuals`` their ``d_i / tol_i`` at the optimum.
    evaluations : int
        Simulations run.
    starts : tuple of dict
        Every local polish: ``start``, ``end`` (parameter vectors), ``cost``.
    warnings : tuple of str
        Rough surface, optimum not unique, bounds hit, parameters not identifiable.
    identifiability : dict
        Singular values, condition number and non-identifiable names (Jacobian).
    recording : str
        The fitted recording.
    model : dict
        ``name`` and ``friction``.
    spec : ValidationSpec
        The spec with the fitted values (for :func:`write_fitted_spec`).
    profiles : bool
        The uncertainty was taken along profiles (the other parameters kept on the
        stick-slip frequency's valley), not slices (:mod:`groanlab.validate.slices`).
    """

    params: dict[str, FittedParameter]
    model_params: dict[str, float]
    cost: float
    cost_at_start: float
    metrics: tuple[str, ...]
    residuals: tuple[float, ...]
    evaluations: int
    starts: tuple[dict[str, Any], ...]
    warnings: tuple[str, ...]
    identifiability: dict[str, Any]
    recording: str
    model: dict[str, str]
    spec: ValidationSpec
    profiles: bool = False

    @property
    def fitted(self) -> tuple[str, ...]:
        """The parameters the data determine (the others are reported, not fitted)."""
        return tuple(n for n, p in self.params.items() if p.identifiable)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``groanlab fit --json`` (without the spec)."""
        return {"params": {n: p.to_dict() for n, p in self.params.items()},
                "fitted": list(self.fitted), "model_params": dict(self.model_params),
                "cost": self.cost, "cost_at_start": self.cost_at_start,
                "metrics": {"names": list(self.metrics), "residuals": list(self.residuals)},
                "evaluations": self.evaluations, "starts": list(self.starts),
                "uncertainty_along": "profiles" if self.profiles else "slices",
                "warnings": list(self.warnings), "identifiability": dict(self.identifiability),
                "recording": self.recording, "model": dict(self.model)}
