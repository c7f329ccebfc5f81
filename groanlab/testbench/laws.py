"""Friction laws of the test bench, written from the papers (not from groanlab.models).

Both laws are switch laws: while the contact sticks, the friction force is the
constraint force, bounded by ``mu_static * N``; while it slips at speed ``u = |v_rel|``
the force is ``sign(v_rel) * mu_slip(u) * N``. Parameter names are those of
``groanlab.models.friction.LAWS``, so one case can be run by the preset too.

``coulomb`` (``mu_s``, ``mu_k``)
    ``mu_slip(u) = mu_k``; static coefficient ``mu_s``.
``stribeck`` (``mu_H``, ``mu_G``, ``c_mu``; Seemann-Hetzler eq. 9)
    ``mu_slip(u) = (mu_H - mu_G) exp(-c_mu u) + mu_G`` with ``c_mu >= 0`` (s/m, or s/rad
    on an angular contact), so mu decays from ``mu_H`` at ``u = 0+`` to ``mu_G``; static
    coefficient ``mu_H`` (mu is continuous at breakaway).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from groanlab.errors import ParameterError

#: Law name -> its coefficient names, in the order of ``groanlab.models.friction.LAWS``.
LAW_PARAMS: dict[str, tuple[str, ...]] = {
    "coulomb": ("mu_s", "mu_k"),
    "stribeck": ("mu_H", "mu_G", "c_mu"),
}


@dataclass(frozen=True)
class SwitchLaw:
    """A switch friction law with its coefficients.

    Attributes
    ----------
    name : str
        ``"coulomb"`` or ``"stribeck"``.
    coefficients : mapping
        Coefficient name -> value (dimensionless; ``c_mu`` in s/m or s/rad).
    """

    name: str
    coefficients: Mapping[str, float]

    @property
    def mu_static(self) -> float:
        """Static coefficient bounding the stick force (1)."""
        c = self.coefficients
        return float(c["mu_s"] if self.name == "coulomb" else c["mu_H"])

    def mu_slip(self, u):
        """Sliding coefficient at slip speed ``u >= 0`` (m/s or rad/s); array or float."""
        c = self.coefficients
        if self.name == "coulomb":
            return c["mu_k"] + 0.0 * np.asarray(u, dtype=float)
        return (c["mu_H"] - c["mu_G"]) * np.exp(-c["c_mu"] * np.asarray(u, dtype=float)) \
            + c["mu_G"]

    def mu_slip_scalar(self, u: float) -> float:
        """:meth:`mu_slip` for one float (no numpy overhead: the integrator's inner loop)."""
        c = self.coefficients
        if self.name == "coulomb":
            return c["mu_k"]
        return (c["mu_H"] - c["mu_G"]) * math.exp(-c["c_mu"] * u) + c["mu_G"]

    def slope(self, u: float) -> float:
        """d mu_slip / d u at ``u`` (s/m or s/rad): the friction slope rho of the papers."""
        c = self.coefficients
        if self.name == "coulomb":
            return 0.0
        return -(c["mu_H"] - c["mu_G"]) * c["c_mu"] * math.exp(-c["c_mu"] * u)

    def to_dict(self) -> dict:
        """``{"law": name, **coefficients}``."""
        return {"law": self.name, **{k: float(v) for k, v in self.coefficients.items()}}


def switch_law(name: str, coefficients: Mapping[str, float]) -> SwitchLaw:
    """A validated :class:`SwitchLaw`.

    Raises
    ------
    ParameterError
        On an unknown law, a missing, unknown, negative or non-finite coefficient, or a
        sliding coefficient above the static one.
    """
    if name not in LAW_PARAMS:
        raise ParameterError(f"test bench: unknown friction law {name!r} "
                             f"(known: {', '.join(LAW_PARAMS)})")
    names = LAW_PARAMS[name]
    extra = set(coefficients) - set(names)
    if extra:
        raise ParameterError(f"test bench: unknown coefficient {sorted(extra)[0]!r} for {name}")
    values = {}
    for key in names:
        if key not in coefficients:
            raise ParameterError(f"test bench: friction law {name} needs {key}")
        x = float(coefficients[key])
        if not (math.isfinite(x) and x >= 0.0):
            raise ParameterError(f"test bench: {key} = {x:g} must be finite and >= 0")
        values[key] = x
    static, slip = (values["mu_s"], values["mu_k"]) if name == "coulomb" else \
        (values["mu_H"], values["mu_G"])
    if slip > static:
        raise ParameterError(f"test bench: sliding coefficient {slip:g} exceeds the static "
                             f"coefficient {static:g}")
    return SwitchLaw(name, values)
