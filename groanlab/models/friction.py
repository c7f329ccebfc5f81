"""Friction laws mu(v): one table, :data:`LAWS`, and one numba source of every formula.

A contact's friction force is ``R = mu(v_rel) * N`` with ``v_rel`` the sliding velocity
(signed so that steady sliding is positive) and ``N`` the normal force. Each law is a
set of scalar ``@numba.njit(cache=True)`` functions selected by an integer law code, so
the engine's kernels and the numpy API (:func:`mu`, :func:`dmu_dv`) evaluate the same
formula. Coefficients are passed as four scalars ``c0..c3`` in the order of
:attr:`LawSpec.params` (scalars, not an array view, keep the kernels free of reference
counting). The kernels compile with ``error_model="numpy"`` (no ZeroDivisionError
checks, which cost several times the formula itself); coefficients are validated first.

Laws
----
``coulomb`` (``mu_s``, ``mu_k``)
    Sliding: ``mu = mu_k sign(v)``. Stick is exact (switch model in the engine): while
    stuck the friction force is the constraint force, bounded by ``mu_s N``.
``stribeck`` (``mu_H``, ``mu_G``, ``c_mu``; Seemann-Hetzler eq. 9)
    Sliding: ``mu = sign(v) [(mu_H - mu_G) exp(-c_mu |v|) + mu_G]``. Convention:
    ``c_mu >= 0`` (s/m), so mu *decays* from ``mu_H`` at ``v = 0+`` to ``mu_G``; the paper
    prints "c_mu < 0", which with its own formula would make mu grow. Stick is exact
    (switch model) with the static coefficient ``mu_0 = mu_H``, the paper's structure
    switching (eqs. 7-8), so mu is continuous at breakaway.
``tanh-exp`` (``mu_k``, ``xi``, ``alpha``, ``sigma``; Wei eq. 4)
    Smooth: ``mu = mu_k (1 + (1/xi - 1) exp(-alpha |v|)) tanh(sigma v)`` with
    ``xi = mu_k / mu_s``. Wei's velocity is the relative angular velocity in rad/s, so
    ``alpha`` and ``sigma`` are in s/rad there (s/m on a translational contact).
    Stick threshold: ``|v| < 2 / sigma``: outside it ``tanh(sigma |v|) > 0.96``, the
    force is on its sliding branch; inside, the steep smoothing segment stands in for
    the stick (Wei's "stick" phases hover there, just above zero).
``linear`` (``mu_s``, ``alpha``, ``v_eps``; student project eq. 3)
    ``mu = sign(v) max(mu_s - alpha |v|, 0)`` for ``|v| >= v_eps``; through zero a steep
    linear segment ``mu = (mu_s - alpha v_eps) v / v_eps`` for ``|v| < v_eps``, continuous
    at ``|v| = v_eps``. Stick threshold: ``|v| < v_eps``.

A state-carrying law (LuGre) would be a :class:`LawSpec` with ``kind = "state"`` and
extra state variables in the engine; none is implemented yet.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.errors import ParameterError

kernel_cache.install()  # before the cache=True kernels below

COULOMB, STRIBECK, TANH_EXP, LINEAR = 0, 1, 2, 3
#: Length of the coefficient vector every law is packed into for the kernels.
N_COEF = 4


#: ``tanh(x) = x + x t Q(t)``, ``t = x^2``, for ``|x| <= 1``: Q's coefficients (constant term
#: first), the degree-14 Chebyshev interpolant of ``(tanh(sqrt t) / sqrt t - 1) / t`` on
#: [0, 1], within 5.6e-17 of it. Computed with mpmath at 50 digits::
#:
#:     q = lambda t: (mp.tanh(mp.sqrt(t)) / mp.sqrt(t) - 1) / t if t else -mp.mpf(1) / 3
#:     _TANH_Q = tuple(float(c) for c in reversed(mp.chebyfit(q, [0, 1], 15)))
_TANH_Q = (-0.33333333333333326, 0.13333333333330813, -0.05396825396636394,
           0.02186948847999737, -0.00886323465252544, 0.0035921197425441464,
           -0.0014557829138450453, 0.0005898067307783174, -0.00023845344045191568,
           9.540778823530722e-05, -3.679721325874468e-05, 1.2889423623414145e-05,
           -3.6986096809521603e-06, 7.386981472384082e-07, -7.41114097654018e-08)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tanh_near_zero(x: float) -> float:
    """tanh(x) for ``|x| <= 1`` from :data:`_TANH_Q` (Estrin's scheme: depth four in t)."""
    c = _TANH_Q
    t = x * x
    t2 = t * t
    t4 = t2 * t2
    t8 = t4 * t4
    a0, a1 = c[0] + c[1] * t, c[2] + c[3] * t
    a2, a3 = c[4] + c[5] * t, c[6] + c[7] * t
    a4, a5 = c[8] + c[9] * t, c[10] + c[11] * t
    a6, a7 = c[12] + c[13] * t, c[14]
    b0, b1, b2, b3 = a0 + a1 * t2, a2 + a3 * t2, a4 + a5 * t2, a6 + a7 * t2
    return x + (x * t) * ((b0 + b1 * t4) + (b2 + b3 * t4) * t8)


@numba.njit(cache=True, error_model="numpy", inline="always")
def fast_tanh(x: float) -> float:
    """tanh(x) with a short dependency chain: the kernels' steps are latency-bound.

    ``|x| <= 1`` (the stick phases of a smooth law): a polynomial, within 2.1e-16
    (relative) of the exact value, as libm's ``tanh`` (2.7e-16, both measured against
    mpmath); beyond: ``sign(x) (1 - e) / (1 + e)``, ``e = exp(-2 |x|)``, within 2.3e-16
    (absolute) of libm; ``|x| > 19``: exactly +-1, as ``(1 - e) / (1 + e)`` rounds there.
    Why: libm's ``tanh`` is the longest latency of a stage, and the polynomial is shorter
    still than ``exp`` and a division (figures: docs/engine.md, design decisions).
    """
    ax = abs(x)
    if ax <= 1.0:
        return _tanh_near_zero(x)
    if ax > 19.0:  # e < 5.6e-17: (1 - e) / (1 + e) rounds to exactly 1; no exp needed
        return math.copysign(1.0, x)
    e = math.exp(-2.0 * ax)
    return math.copysign((1.0 - e) / (1.0 + e), x)


@numba.njit(cache=True, error_model="numpy")
def slip_magnitude(law: int, c0: float, c1: float, c2: float, c3: float, u: float) -> float:
    """|mu| of a switch law while sliding at speed ``u`` (>= 0), continued to u < 0.

    For ``u < 0`` (trial stages of a step that overshoots the end of a slip phase) the
    Stribeck law is continued by its tangent at 0, ``(mu_H - mu_G)(1 - c_mu u) + mu_G``
    (value and slope continuous), not by ``exp(-c_mu u)``: a too-large trial step after a
    breakaway reaches ``c_mu |u| > 709``, where the exponential overflows to inf, and
    the stages' ``inf - inf`` gives a NaN error estimate instead of a rejected step.

    Parameters
    ----------
    law : int
        :data:`COULOMB` or :data:`STRIBECK`.
    c0, c1, c2, c3 : float
        Coefficients (``mu_s, mu_k`` or ``mu_H, mu_G, c_mu``; unused ones ignored).
    u : float
        Sliding speed in the direction of the current slip phase (m/s or rad/s).
    """
    if law == COULOMB:
        return c1
    if u < 0.0:
        return (c0 - c1) * (1.0 - c2 * u) + c1
    return (c0 - c1) * math.exp(-c2 * u) + c1


@numba.njit(cache=True, error_model="numpy")
def slip_magnitude_slope(law: int, c0: float, c1: float, c2: float, c3: float, u: float) -> float:
    """d|mu|/du of a switch law while sliding at speed ``u`` (1/(m/s) or 1/(rad/s))."""
    if law == COULOMB:
        return 0.0
    return -(c0 - c1) * c2 * math.exp(-c2 * max(u, 0.0))


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tanh_exp(c0: float, c1: float, c2: float, c3: float, v: float) -> tuple[float, float]:
    """``(mu, d mu / d v)`` of the ``tanh-exp`` law at ``v`` (coefficients ``mu_k, xi, alpha,
    sigma``), from one pair of exponentials. It, :func:`fast_tanh` and
    :func:`_tanh_near_zero` are inlined by numba into the laws that call them, so that
    each law is one function without calls for LLVM to inline into the kernels' stages (a
    caller of one of the pair gets only its arithmetic): left to LLVM, the per-shape
    kernel called ``_tanh_exp`` at every stage (docs/engine.md, design decisions)."""
    d = 1.0 / c1 - 1.0
    e = math.exp(-c2 * abs(v))
    th = fast_tanh(c3 * v)
    sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    mu = c0 * (1.0 + d * e) * th
    return mu, c0 * (d * (-c2 * sgn) * e * th + (1.0 + d * e) * c3 * (1.0 - th * th))


@numba.njit(cache=True, error_model="numpy")
def mu_scalar(law: int, c0: float, c1: float, c2: float, c3: float, v: float) -> float:
    """Friction coefficient at sliding velocity ``v`` (sign(0) = 0 for switch laws)."""
    if law == COULOMB or law == STRIBECK:
        if v == 0.0:
            return 0.0
        s = 1.0 if v > 0.0 else -1.0
        return s * slip_magnitude(law, c0, c1, c2, c3, abs(v))
    if law == TANH_EXP:
        return _tanh_exp(c0, c1, c2, c3, v)[0]
    # LINEAR
    if abs(v) < c2:
        return (c0 - c1 * c2) * v / c2
    s = 1.0 if v > 0.0 else -1.0
    return s * max(c0 - c1 * abs(v), 0.0)


@numba.njit(cache=True, error_model="numpy")
def dmu_scalar(law: int, c0: float, c1: float, c2: float, c3: float, v: float) -> float:
    """d mu / d v at ``v`` (s/m, or s/rad on angular contacts); one-sided limit at 0."""
    if law == COULOMB or law == STRIBECK:
        return slip_magnitude_slope(law, c0, c1, c2, c3, abs(v))
    if law == TANH_EXP:
        return _tanh_exp(c0, c1, c2, c3, v)[1]
    if abs(v) < c2:
        return (c0 - c1 * c2) / c2
    if c0 - c1 * abs(v) <= 0.0:
        return 0.0
    return -c1


@numba.njit(cache=True, error_model="numpy")
def mu_and_slope(law: int, c0: float, c1: float, c2: float, c3: float, v: float
                 ) -> tuple[float, float]:
    """``(mu_scalar, dmu_scalar)`` at ``v``, sharing the exponentials of ``tanh-exp``: for
    the stiff integrator, which needs the slope at the end of every step it takes."""
    if law == TANH_EXP:
        return _tanh_exp(c0, c1, c2, c3, v)
    return mu_scalar(law, c0, c1, c2, c3, v), dmu_scalar(law, c0, c1, c2, c3, v)


@numba.njit(cache=True, error_model="numpy")
def _mu_array(law: int, c: np.ndarray, v: np.ndarray, derivative: bool) -> np.ndarray:
    out = np.empty(v.size)
    for i in range(v.size):
        if derivative:
            out[i] = dmu_scalar(law, c[0], c[1], c[2], c[3], v[i])
        else:
            out[i] = mu_scalar(law, c[0], c[1], c[2], c[3], v[i])
    return out


@dataclass(frozen=True)
class LawParam:
    """One coefficient of a friction law: name, default, unit, lower bound and meaning."""

    name: str
    default: float
    unit: str
    minimum: float
    doc: str
    strict: bool = False  # True: must be > minimum, else >= minimum


@dataclass(frozen=True)
class LawSpec:
    """A friction law in the registry :data:`LAWS`.

    Attributes
    ----------
    name : str
        Law name (``--friction`` choice).
    code : int
        Integer code used by the numba kernels.
    kind : str
        ``"switch"`` (exact stick through the switch model), ``"smooth"`` (stick is
        ``|v| <`` :meth:`stick_threshold`) or ``"state"`` (reserved for LuGre).
    params : tuple of LawParam
        Coefficients, in kernel order.
    formula : str
        One-line formula for listings.
    source : str
        Where the law comes from.
    """

    name: str
    code: int
    kind: str
    params: tuple[LawParam, ...]
    formula: str
    source: str

    @property
    def param_names(self) -> tuple[str, ...]:
        """Coefficient names in kernel order."""
        return tuple(p.name for p in self.params)

    def defaults(self) -> dict[str, float]:
        """Default coefficients."""
        return {p.name: p.default for p in self.params}

    def coefficients(self, values: Mapping[str, float], *, where: str = "") -> np.ndarray:
        """Validate ``values`` (name -> float) and pack them into the kernel vector.

        Raises
        ------
        ParameterError
            On an unknown or missing name, a non-finite value, a value below its bound,
            or ``mu_k > mu_s`` (Coulomb).
        """
        prefix = f"{where}: " if where else ""
        unknown = set(values) - set(self.param_names)
        if unknown:
            raise ParameterError(f"{prefix}unknown parameter {sorted(unknown)[0]!r} for friction "
                                 f"law {self.name!r} (known: {', '.join(self.param_names)})")
        packed = np.zeros(N_COEF)
        for i, p in enumerate(self.params):
            if p.name not in values:
                raise ParameterError(f"{prefix}friction law {self.name!r} needs {p.name}")
            x = float(values[p.name])
            low_ok = x > p.minimum if p.strict else x >= p.minimum
            if not math.isfinite(x) or not low_ok:
                rel = ">" if p.strict else ">="
                raise ParameterError(f"{prefix}parameter {p.name} = {x:g} must be finite and "
                                     f"{rel} {p.minimum:g} ({p.doc})")
            packed[i] = x
        if self.code == COULOMB and packed[1] > packed[0]:
            raise ParameterError(f"{prefix}parameter mu_k = {packed[1]:g} exceeds mu_s = "
                                 f"{packed[0]:g} (kinetic friction cannot exceed static)")
        return packed

    def static_coefficient(self, c: np.ndarray) -> float:
        """Static coefficient bounding the stick force (switch laws), else NaN."""
        return float(c[0]) if self.kind == "switch" else float("nan")

    def stick_threshold(self, c: np.ndarray) -> float:
        """|v| below which a smooth law counts as stuck (0 for switch laws: exact state)."""
        if self.code == TANH_EXP:
            return 2.0 / float(c[3])
        if self.code == LINEAR:
            return float(c[2])
        return 0.0


def _p(name: str, default: float, unit: str, minimum: float, doc: str,
       strict: bool = False) -> LawParam:
    return LawParam(name, default, unit, minimum, doc, strict)


#: Friction law name -> specification. The one list of laws (``--friction``, docs).
LAWS: dict[str, LawSpec] = {spec.name: spec for spec in (
    LawSpec("coulomb", COULOMB, "switch", (
        _p("mu_s", 0.6, "1", 0.0, "static friction coefficient"),
        _p("mu_k", 0.4, "1", 0.0, "kinetic friction coefficient, <= mu_s"),
    ), "mu = mu_k sign(v); stick while |R| <= mu_s N", "Coulomb; switch model (Leine)"),
    LawSpec("stribeck", STRIBECK, "switch", (
        _p("mu_H", 0.6, "1", 0.0, "static (Haft) coefficient, mu at v = 0+"),
        _p("mu_G", 0.4, "1", 0.0, "sliding (Gleit) coefficient, mu as |v| -> inf"),
        _p("c_mu", 20.0, "s/m", 0.0, "decay rate of mu with |v|"),
    ), "mu = sign(v) [(mu_H - mu_G) exp(-c_mu |v|) + mu_G]; stick while |R| <= mu_H N",
        "Seemann-Hetzler eq. 9 (decaying convention c_mu >= 0)"),
    LawSpec("tanh-exp", TANH_EXP, "smooth", (
        _p("mu_k", 0.39, "1", 0.0, "kinetic friction coefficient"),
        _p("xi", 0.65, "1", 0.0, "mu_k / mu_s", strict=True),
        _p("alpha", 2.0, "s/m", 0.0, "exponential decay factor"),
        _p("sigma", 50.0, "s/m", 0.0, "tanh smoothing factor", strict=True),
    ), "mu = mu_k (1 + (1/xi - 1) exp(-alpha |v|)) tanh(sigma v)", "Wei et al. 2015 eq. 4"),
    LawSpec("linear", LINEAR, "smooth", (
        _p("mu_s", 0.6, "1", 0.0, "static friction coefficient (mu at |v| = 0+)"),
        _p("alpha", 100.0, "s/m", 0.0, "slope of the decrease of mu with |v|"),
        _p("v_eps", 1e-5, "m/s", 0.0, "half-width of the steep segment through 0",
           strict=True),
    ), "mu = sign(v) max(mu_s - alpha |v|, 0), steep linear through |v| < v_eps",
        "student project (Sakdaprayoon et al.) eq. 3"),
)}


def law_spec(name: str) -> LawSpec:
    """The :class:`LawSpec` called ``name``, or a ParameterError listing the laws."""
    try:
        return LAWS[name]
    except KeyError:
        raise ParameterError(f"unknown friction law {name!r} (known: {', '.join(LAWS)})") from None


def _evaluate(name: str, v, coefficients: Mapping[str, float] | None,
              derivative: bool) -> np.ndarray:
    spec = law_spec(name)
    c = spec.coefficients({**spec.defaults(), **(coefficients or {})})
    vv = np.atleast_1d(np.asarray(v, dtype=np.float64)).ravel()
    out = _mu_array(spec.code, c, vv, derivative)
    return out.reshape(np.shape(v))


def mu(name: str, v, **coefficients: float) -> np.ndarray:
    """Friction coefficient of law ``name`` at sliding velocities ``v``.

    Parameters
    ----------
    name : str
        A law in :data:`LAWS`.
    v : array_like
        Sliding velocity (m/s, or rad/s on angular contacts).
    **coefficients
        Law coefficients; missing ones take the law's defaults.

    Returns
    -------
    ndarray
        mu(v), same shape as ``v`` (0 at v = 0 for switch laws, whose stick force is set
        by the constraint).
    """
    return _evaluate(name, v, coefficients, False)


def dmu_dv(name: str, v, **coefficients: float) -> np.ndarray:
    """Slope d mu / d v of law ``name`` at ``v`` (s/m or s/rad), as :func:`mu`."""
    return _evaluate(name, v, coefficients, True)
