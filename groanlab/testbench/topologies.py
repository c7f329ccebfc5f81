"""Equations of motion of the test bench's topologies, written from the source papers.

Every topology is ``M q'' + C q' + K q = B R`` with one friction contact: sliding
velocity ``v_rel = w . q' + v_drive`` (positive in steady sliding) and friction force
``R`` (N) on the generalised forces ``B``. Names, parameters and defaults follow the
presets of the same name (``groanlab models``), so one case runs in both; nothing here
is taken from ``groanlab.models`` (the test suite compares the two).

``minimal-1dof`` (student project, eq. 1; mass on a belt)
    ``m x'' + c x' + k x = R``, ``v_rel = V - x'``.
``caliper-disc-2dof`` (student project 1-DOF + 1-DOF, eqs. 4-7)
    ``m1 x1'' + c1 x1' + k1 x1 = -R`` (caliper, x1 relative to the chassis creeping at
    v_belt), ``m2 x2'' + c2 x2' + k2 x2 = R`` (disc, wheel, tyre),
    ``v_rel = v_belt + x1' - x2'``.
``seemann-hetzler-2dof`` (Seemann & Hetzler, eqs. 1-2, 7-8)
    per pad ``m x'' + d2 x' + c2 x = R``; disc ``J alpha'' + d1 alpha' + c1 alpha = -2 b R``
    (both pads act on it), ``v_rel = b (alpha' + v_car / r) - x'``.
``wei-4dof`` (Wei et al. 2015, eqs. 3-8; angular contact, v_rel in rad/s)
    driveline theta1..theta3 in the frame turning at ``V / R``, brake theta4 absolute;
    friction torque ``r_b F_N mu`` on rotor (-), tyre (+) and brake (+),
    ``v_rel = V / R + theta2' - theta4'``.

The pad acceleration (m/s^2) is ``pad . q''``: the caliper/pad coordinate, tangential at
the friction radius for the torsional models.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from groanlab.errors import ParameterError


@dataclass(frozen=True)
class Topology:
    """One lumped friction oscillator of the test bench.

    Attributes
    ----------
    name : str
        Topology (the preset of the same name).
    dof_names : tuple of str
        Coordinates (m or rad).
    M, C, K : ndarray
        Mass (kg, kg m^2), damping (N s/m, N m s/rad) and stiffness matrices.
    w : ndarray
        ``v_rel = w . q' + v_drive``.
    v_drive : float
        Drive part of the sliding velocity (m/s; rad/s for ``wei-4dof``).
    B : ndarray
        Generalised force per newton of friction force R (1, or m for torques).
    normal_force : float
        Normal force N (N).
    pad, disc : ndarray
        Pad and disc tangential accelerations as ``pad . q''`` (m/s^2).
    params : mapping
        Structural parameters (SI, preset names).
    """

    name: str
    dof_names: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    w: np.ndarray
    v_drive: float
    B: np.ndarray
    normal_force: float
    pad: np.ndarray
    disc: np.ndarray
    params: Mapping[str, float] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.dof_names)

    def stuck_natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz) with the contact free (sliding, no friction slope)."""
        lam = np.linalg.eigvals(np.linalg.solve(self.M, self.K)).real
        return np.sort(np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi))


def _spring(mat: np.ndarray, i: int, j: int | None, value: float) -> None:
    mat[i, i] += value
    if j is not None:
        mat[j, j] += value
        mat[i, j] -= value
        mat[j, i] -= value


def _minimal(p) -> Topology:
    return Topology("minimal-1dof", ("x",), np.array([[p["m"]]]), np.array([[p["c"]]]),
                    np.array([[p["k"]]]), np.array([-1.0]), p["V"], np.array([1.0]), p["F"],
                    np.array([1.0]), np.array([0.0]), p)


def _caliper_disc(p) -> Topology:
    return Topology("caliper-disc-2dof", ("x1", "x2"), np.diag([p["m1"], p["m2"]]),
                    np.diag([p["c1"], p["c2"]]), np.diag([p["k1"], p["k2"]]),
                    np.array([1.0, -1.0]), p["v_belt"], np.array([-1.0, 1.0]), p["F"],
                    np.array([1.0, 0.0]), np.array([0.0, 1.0]), p)


def _seemann_hetzler(p) -> Topology:
    b = p["b"]
    return Topology("seemann-hetzler-2dof", ("x", "alpha"), np.diag([p["m"], p["J"]]),
                    np.diag([p["d2"], p["d1"]]), np.diag([p["c2"], p["c1"]]),
                    np.array([-1.0, b]), b * p["v_car"] / p["r"], np.array([1.0, -2.0 * b]),
                    p["N"], np.array([1.0, 0.0]), np.array([0.0, b]), p)


def _wei(p) -> Topology:
    C, K = np.zeros((4, 4)), np.zeros((4, 4))
    _spring(C, 0, None, p["d1"])
    _spring(C, 0, 1, p["c1"])
    _spring(K, 0, 1, p["k1"])
    _spring(C, 1, 2, p["c2"])
    _spring(K, 1, 2, p["k2"])
    _spring(C, 3, None, p["c3"])
    _spring(K, 3, None, p["k3"])
    r_b = p["r_b"]
    return Topology("wei-4dof", ("theta1", "theta2", "theta3", "theta4"),
                    np.diag([p["J1"], p["J2"], p["J3"], p["J4"]]), C, K,
                    np.array([0.0, 1.0, 0.0, -1.0]), p["V"] / p["R"],
                    np.array([0.0, -r_b, r_b, r_b]), p["F_N"],
                    np.array([0.0, 0.0, 0.0, r_b]), np.array([0.0, r_b, 0.0, 0.0]), p)


#: Topology -> (builder, default parameters in SI, which parameters carry which scaling).
#: Scaling kinds: "k" stiffness, "c" damping, "N" normal force, "v" drive speed, "-" none
#: (see :func:`scaled_params`).
TOPOLOGIES = {
    "minimal-1dof": (_minimal, {"m": 5.0, "k": 1e4, "c": 1.0, "F": 10.0, "V": 1e-3},
                     {"k": "k", "c": "c", "F": "N", "V": "v"}),
    "caliper-disc-2dof": (_caliper_disc, {"m1": 5.0, "m2": 5.0, "k1": 1e4, "k2": 2e3,
                                          "c1": 1.0, "c2": 1.0, "v_belt": 1e-3, "F": 10.0},
                          {"k1": "k", "k2": "k", "c1": "c", "c2": "c", "F": "N",
                           "v_belt": "v"}),
    "seemann-hetzler-2dof": (_seemann_hetzler, {"m": 0.5, "c2": 1e6, "d2": 20.0, "J": 1.2,
                                                "c1": 3e4, "d1": 50.0, "b": 0.15, "r": 0.3,
                                                "v_car": 0.1, "N": 3000.0},
                             {"c2": "k", "c1": "k", "d2": "c", "d1": "c", "N": "N",
                              "v_car": "v"}),
    "wei-4dof": (_wei, {"J1": 0.0018, "J2": 0.1094, "J3": 6.25, "J4": 0.0625, "k1": 5.31e4,
                        "k2": 1.41e6, "k3": 2e5, "c1": 1.0, "c2": 3.0, "c3": 20.0, "d1": 30.0,
                        "F_N": 1000.0, "R": 0.35, "r_b": 0.13, "V": 0.05},
                 {"k1": "k", "k2": "k", "k3": "k", "c1": "c", "c2": "c", "c3": "c",
                  "d1": "c", "F_N": "N", "V": "v"}),
}


def topology(name: str, params: Mapping[str, float] | None = None) -> Topology:
    """Build topology ``name`` with ``params`` (SI, preset names) over its defaults.

    Raises
    ------
    ParameterError
        On an unknown topology or parameter, or a non-finite or non-positive mass.
    """
    if name not in TOPOLOGIES:
        raise ParameterError(f"test bench: unknown topology {name!r} "
                             f"(known: {', '.join(TOPOLOGIES)})")
    build, defaults, _ = TOPOLOGIES[name]
    params = dict(params or {})
    unknown = set(params) - set(defaults)
    if unknown:
        raise ParameterError(f"test bench: {name} has no parameter {sorted(unknown)[0]!r} "
                             f"(known: {', '.join(defaults)})")
    values = {k: float(params.get(k, v)) for k, v in defaults.items()}
    if not all(np.isfinite(list(values.values()))):
        raise ParameterError(f"test bench: {name}: every parameter must be finite")
    topo = build(values)
    if np.any(np.diag(topo.M) <= 0):
        raise ParameterError(f"test bench: {name}: masses and inertias must be > 0")
    return topo


def scaled_params(name: str, params: Mapping[str, float], *, time: float,
                  length: float) -> dict[str, float]:
    """Parameters of a motion ``length`` times larger and ``time`` times faster.

    With every stiffness times ``time**2``, damping times ``time``, normal force times
    ``time**2 * length`` and drive speed times ``time * length`` (masses, radii unchanged),
    the solution is ``q'(t) = length * q(time * t)`` for Coulomb friction (and for
    Stribeck when ``c_mu`` is divided by ``time * length``): every frequency is ``time``
    times higher and the accelerations ``length * time**2`` times larger.
    """
    factor = {"k": time ** 2, "c": time, "N": time ** 2 * length, "v": time * length, "-": 1.0}
    kinds = TOPOLOGIES[name][2]
    return {k: v * factor[kinds.get(k, "-")] for k, v in params.items()}
