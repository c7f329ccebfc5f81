"""Linear stability of steady sliding of a :class:`~groanlab.models.lumped.Model`.

:func:`stability` linearises a model about steady sliding (every contact sliding at its
drive velocity, ``q' = 0``) using the friction law's slope there, or a slope ``rho``
given directly (Seemann-Hetzler Fig. 15), and returns eigenvalues, damped natural
frequencies, damping ratios and the Liénard–Chipart test of the sliding system and of
the stuck system (every contact stuck: one degree of freedom fewer per contact).
:func:`stability_map` does the same over a grid of two parameters (``rho`` may be one of
them), vectorised over the grid. The matrices and verdicts are explained in
:mod:`groanlab.dynamics.linear` and :mod:`groanlab.dynamics.verdict`.

Example::

    >>> from groanlab import preset                                    # doctest: +SKIP
    >>> stability(preset("minimal-1dof"), rho=-0.5).stable              # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.dynamics.linear import sliding_matrix, state_matrix, steady_state, stuck_matrices
from groanlab.dynamics.verdict import LinearStability, assess, assess_grid
from groanlab.errors import ParameterError
from groanlab.models.friction import dmu_dv, mu
from groanlab.models.lumped import Model

#: Name of the pseudo-parameter "friction slope at steady sliding" in maps and the CLI.
RHO = "rho"


@dataclass(frozen=True)
class ContactArrays:
    """The contacts of a model stacked as arrays (rows = contacts)."""

    W: np.ndarray            #: (c, n) velocity directions w_j
    B: np.ndarray            #: (c, n) force directions B_j
    normal_force: np.ndarray  #: (c,) N
    v_drive: np.ndarray      #: (c,) m/s or rad/s
    mu: np.ndarray           #: (c,) friction coefficient at steady sliding
    slope: np.ndarray        #: (c,) d mu / d v_rel at steady sliding (s/m or s/rad)


def contact_arrays(model: Model, *, rho: float | None = None) -> ContactArrays:
    """Stack the contacts of ``model`` and evaluate mu and its slope at steady sliding.

    Parameters
    ----------
    model : Model
    rho : float, optional
        Friction slope ``d mu / d v_rel`` to use at every contact instead of the law's.
    """
    if not model.contacts:
        raise ParameterError(f"model {model.name!r} has no friction contact")
    W = np.array([c.w for c in model.contacts])
    B = np.array([c.B for c in model.contacts])
    N = np.array([c.normal_force for c in model.contacts])
    v = np.array([c.v_drive for c in model.contacts])
    for i, speed in enumerate(v):
        if speed == 0.0:
            raise ParameterError(f"model {model.name!r} contact {i}: v_drive = 0, there is "
                                 "no steady sliding (set the sliding speed)")
    mu0 = np.array([float(mu(c.law, c.v_drive, **c.coefficients)) for c in model.contacts])
    if rho is None:
        slope = np.array([float(dmu_dv(c.law, c.v_drive, **c.coefficients))
                          for c in model.contacts])
    else:
        if not np.isfinite(rho):
            raise ParameterError(f"rho = {rho} must be finite")
        slope = np.full(len(model.contacts), float(rho))
    return ContactArrays(W, B, N, v, mu0, slope)


@dataclass(frozen=True)
class SteadySliding:
    """Linear stability of a model's steady sliding state.

    Attributes
    ----------
    model : Model
    contacts : ContactArrays
        mu, slope, normal force and drive velocity per contact.
    q0 : array (n,)
        Static deflection at steady sliding (SI per coordinate).
    sliding : LinearStability
        The system linearised about steady sliding (state of size 2n).
    stuck : LinearStability
        The stuck system (state of size 2(n - c)).
    rho : float or None
        The slope given directly, if any.
    """

    model: Model
    contacts: ContactArrays
    q0: np.ndarray
    sliding: LinearStability
    stuck: LinearStability
    rho: float | None = None

    @property
    def stable(self) -> bool:
        """Whether steady sliding is asymptotically stable."""
        return self.sliding.stable

    def to_dict(self) -> dict:
        """The JSON of ``groanlab stability`` (complex numbers as complex)."""
        out = {"model": self.model.name, "params": dict(self.model.params),
               "rho": self.rho,
               "steady_state": {"q0": dict(zip(self.model.dof_names, self.q0)),
                                "v_rel": list(self.contacts.v_drive),
                                "mu": list(self.contacts.mu),
                                "slope": list(self.contacts.slope),
                                "normal_force": list(self.contacts.normal_force)}}
        out.update(self.sliding.to_dict())
        out["stuck"] = self.stuck.to_dict()
        return out


def stability(model: Model, *, rho: float | None = None) -> SteadySliding:
    """Linear stability of steady sliding, and the modes of the stuck system.

    Parameters
    ----------
    model : Model
        Any model (preset or user model).
    rho : float, optional
        Friction slope ``d mu / d v_rel`` at steady sliding (s/m or s/rad) used at every
        contact instead of the law's own slope.

    Returns
    -------
    SteadySliding

    Raises
    ------
    ParameterError
        No contact, a contact with ``v_drive = 0``, a static load on a rigid-body mode
        (no steady state), or degenerate stuck constraints.
    """
    arrays = contact_arrays(model, rho=rho)
    load = model.f_ext + arrays.B.T @ (arrays.mu * arrays.normal_force)
    q0 = steady_state(model.K, load)
    A = sliding_matrix(model.M, model.C, model.K, arrays.W, arrays.B,
                       arrays.normal_force, arrays.slope)
    stuck = assess(state_matrix(*stuck_matrices(model.M, model.C, model.K,
                                                arrays.W, arrays.B)))
    return SteadySliding(model, arrays, q0, assess(A), stuck, rho)


def _grid_matrices(model: Model, name1: str, values1: np.ndarray, name2: str,
                   values2: np.ndarray) -> np.ndarray:
    """State matrices (n1, n2, 2n, 2n) over the grid."""
    out = None
    cache: dict[tuple, tuple[Model, ContactArrays]] = {}
    for i, v1 in enumerate(values1):
        for j, v2 in enumerate(values2):
            params = {k: v for k, v in ((name1, v1), (name2, v2)) if k != RHO}
            rho = v1 if name1 == RHO else (v2 if name2 == RHO else None)
            key = tuple(sorted(params.items()))
            if key not in cache:
                changes: dict[str, Any] = {k: float(v) for k, v in params.items()}
                m = model.with_params(**changes) if changes else model
                cache[key] = (m, contact_arrays(m))
            m, arrays = cache[key]
            slope = arrays.slope if rho is None else np.full_like(arrays.slope, rho)
            A = sliding_matrix(m.M, m.C, m.K, arrays.W, arrays.B, arrays.normal_force, slope)
            if out is None:
                out = np.empty((len(values1), len(values2), *A.shape))
            out[i, j] = A
    if out is None:  # an empty grid
        return np.empty((len(values1), len(values2), 0, 0))
    return out


@dataclass(frozen=True)
class StabilityMap:
    """Stability of steady sliding over a grid of two parameters (:func:`stability_map`).

    Attributes
    ----------
    model : str
        Model name.
    params : tuple of str
        The two parameter names (rows, columns).
    values : tuple of array
        Their grid values (their units; ``rho`` in s/m).
    stable : array (n1, n2) of bool
        Stable by the eigenvalues.
    stable_hurwitz : array (n1, n2) of bool
        Stable by the Liénard–Chipart test.
    max_real_part : array (n1, n2)
        Largest eigenvalue real part (1/s).
    agree : bool
        The two grids are equal.
    border, border_hurwitz : tuple of dict
        ``{name1: x, name2: y}`` midpoints between neighbours with different verdicts,
        by the eigenvalues and by the Hurwitz grid.
    """

    model: str
    params: tuple[str, str]
    values: tuple[np.ndarray, np.ndarray]
    stable: np.ndarray
    stable_hurwitz: np.ndarray
    max_real_part: np.ndarray
    agree: bool
    border: tuple[dict[str, float], ...]
    border_hurwitz: tuple[dict[str, float], ...]

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``groanlab stability --map`` (arrays as nested lists)."""
        return {"model": self.model, "params": list(self.params),
                "values": [v.tolist() for v in self.values],
                "stable": self.stable.tolist(), "stable_hurwitz": self.stable_hurwitz.tolist(),
                "max_real_part": np.asarray(self.max_real_part).tolist(),
                "agree": self.agree, "border": list(self.border),
                "border_hurwitz": list(self.border_hurwitz)}


def stability_map(model: Model, first: tuple[str, Sequence[float]],
                  second: tuple[str, Sequence[float]]) -> StabilityMap:
    """Stability of steady sliding over a grid of two parameters, vectorised.

    Parameters
    ----------
    model : Model
    first, second : (name, values)
        Model parameters (``model.params``) or ``"rho"`` (the friction slope at steady
        sliding, s/m), with their grid values.

    Returns
    -------
    StabilityMap
        Verdicts by the eigenvalues and by Liénard–Chipart, n1 x n2, and their borders.
    """
    (name1, values1), (name2, values2) = first, second
    for name in (name1, name2):
        if name != RHO and name not in model.params:
            raise ParameterError(f"model {model.name!r} has no parameter {name!r} (known: "
                                 f"{', '.join([RHO, *model.params])})")
    if name1 == name2:
        raise ParameterError(f"stability map: the two parameters are both {name1!r}")
    v1 = np.asarray(values1, dtype=float)
    v2 = np.asarray(values2, dtype=float)
    grid = assess_grid(_grid_matrices(model, name1, v1, name2, v2))
    stable, hurwitz = grid["stable_eigenvalues"], grid["stable_hurwitz"]
    return StabilityMap(model.name, (name1, name2), (v1, v2), stable, hurwitz,
                        grid["max_real_part"], bool(np.array_equal(stable, hurwitz)),
                        tuple(border(stable, name1, v1, name2, v2)),
                        tuple(border(hurwitz, name1, v1, name2, v2)))


def border(stable: np.ndarray, name1: str, v1: np.ndarray, name2: str,
           v2: np.ndarray) -> list[dict[str, float]]:
    """Midpoints between grid neighbours whose verdicts differ (the stability border)."""
    points = []
    for i, j in zip(*np.nonzero(stable[1:, :] != stable[:-1, :])):
        points.append({name1: float(0.5 * (v1[i] + v1[i + 1])), name2: float(v2[j])})
    for i, j in zip(*np.nonzero(stable[:, 1:] != stable[:, :-1])):
        points.append({name1: float(v1[i]), name2: float(0.5 * (v2[j] + v2[j + 1]))})
    return points
