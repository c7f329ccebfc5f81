"""Stability verdicts of state matrices: by eigenvalues and by Liénard–Chipart, side by side.

Verdicts are ``"stable"`` (every eigenvalue has a negative real part),
``"marginally stable"`` (no eigenvalue to the right, but some on the imaginary axis: a
simple or semisimple zero eigenvalue from a rigid-body mode, or an undamped pair) and
``"unstable"``.

The two routes:

- eigenvalues (:func:`numpy.linalg.eigvals`): an eigenvalue with ``|lambda| <= ratio * s``
  counts as zero and one with ``|Re lambda| <= ratio * s`` as on the axis, where ``s`` is
  the matrix's scale (see :mod:`groanlab.dynamics.polynomial`) and ``ratio =``
  :data:`~groanlab.dynamics.polynomial.ZERO_ROOT_RATIO`;
- the characteristic polynomial from the matrix: ``m`` zero roots are factored out
  (trailing coefficients that vanish), the Liénard–Chipart conditions are applied to the
  rest, and if ``m > 0`` the zero eigenvalue must be semisimple (``m`` = nullity of A) for
  "marginally stable"; a Jordan block (a rigid body drifting) is "unstable". A Hurwitz
  determinant that is zero to roundoff (below
  :data:`~groanlab.dynamics.polynomial.ZERO_DETERMINANT_RATIO` of its Hadamard bound)
  means roots on the imaginary axis (an undamped pair): "marginally stable" unless
  another condition fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from groanlab.dynamics.linear import modes
from groanlab.dynamics.polynomial import (
    ZERO_DETERMINANT_RATIO,
    ZERO_ROOT_RATIO,
    characteristic_polynomial,
    hurwitz_determinant_bounds,
    is_hurwitz,
    lienard_chipart,
    strip_zero_roots,
)

STABLE, MARGINAL, UNSTABLE = "stable", "marginally stable", "unstable"


@dataclass(frozen=True)
class LinearStability:
    """Eigenvalues, modes and the Hurwitz test of one state matrix.

    Attributes
    ----------
    eigenvalues : complex array
        All eigenvalues (1/s), sorted by real part, largest first.
    frequencies_hz, damping_ratios : arrays
        One per mode (conjugate pairs once, see :func:`groanlab.dynamics.linear.modes`).
    mode_eigenvalues : complex array
        The eigenvalue of each mode, same order.
    verdict : str
        Verdict from the eigenvalues.
    marginal : complex array
        Eigenvalues counted as on the imaginary axis (zero or undamped).
    hurwitz : dict
        ``coefficients`` (a_0..a_n, units 1/s^k), ``scale_per_s``, ``zero_roots``,
        ``conditions`` (name, value, pass; on the polynomial with zero roots removed),
        ``verdict``.
    """

    eigenvalues: np.ndarray
    mode_eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    verdict: str
    marginal: np.ndarray
    hurwitz: dict = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        """True when asymptotically stable (every eigenvalue strictly in the left half)."""
        return self.verdict == STABLE

    @property
    def agree(self) -> bool:
        """Whether the Liénard–Chipart verdict equals the eigenvalue verdict."""
        return self.hurwitz.get("verdict") == self.verdict

    def to_dict(self) -> dict:
        """JSON-ready dict (complex numbers stay complex; the CLI writes them as [re, im])."""
        return {
            "stable": self.stable, "verdict": self.verdict,
            "eigenvalues": list(self.eigenvalues),
            "natural_frequencies_hz": list(self.frequencies_hz),
            "damping_ratios": list(self.damping_ratios),
            "mode_eigenvalues": list(self.mode_eigenvalues),
            "marginal": list(self.marginal),
            "hurwitz": self.hurwitz, "hurwitz_agrees": self.agree,
        }


def eigen_verdict(eigenvalues: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Verdict codes (0 stable, 1 marginal, 2 unstable) and zero-count, batched.

    Parameters
    ----------
    eigenvalues : complex array (..., n)
    scale : array (...)
        Time scale ``s`` of each matrix (1/s).
    """
    lam = np.asarray(eigenvalues)
    tol = ZERO_ROOT_RATIO * np.asarray(scale)[..., None]
    on_axis = np.abs(lam.real) <= tol
    right = (lam.real > tol).any(axis=-1)
    code = np.where(right, 2, np.where(on_axis.any(axis=-1), 1, 0))
    return code, (np.abs(lam) <= tol).sum(axis=-1)


def _nullity(A: np.ndarray, scale: float) -> int:
    if A.size == 0:
        return 0
    singular_values = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(singular_values <= ZERO_ROOT_RATIO * max(scale, singular_values[0])))


def hurwitz_report(A: np.ndarray) -> dict:
    """The Liénard–Chipart test of one state matrix, with values in physical units.

    Parameters
    ----------
    A : array (n, n)
        State matrix (1/s).

    Returns
    -------
    dict
        See :class:`LinearStability`. A condition's value is ``a_k`` (1/s^k) or
        ``Delta_k`` (1/s^(k(k+1)/2)); its ``pass`` flag is the sign test on the scaled
        polynomial (the same sign, computed without overflow).
    """
    coefficients, scaled, s = characteristic_polynomial(A, scaled=True)
    reduced, m = strip_zero_roots(scaled)
    bounds = hurwitz_determinant_bounds(reduced) if len(reduced) > 1 else np.zeros(0)
    conditions = []
    on_axis = False
    for name, value in lienard_chipart(reduced).items():
        k = int(name[1:])
        exponent = k if name.startswith("a") else k * (k + 1) // 2
        zero = name.startswith("H") and abs(value) <= ZERO_DETERMINANT_RATIO * bounds[k - 1]
        on_axis |= bool(zero)
        conditions.append({"name": name, "value": float(value) * float(s) ** exponent,
                           "scaled_value": float(value), "pass": bool(value > 0 and not zero),
                           "zero": bool(zero)})
    if any(not c["pass"] and not c["zero"] for c in conditions):
        verdict = UNSTABLE
    elif m > 0 and _nullity(A, float(s)) != m:
        verdict = UNSTABLE  # a Jordan block at 0: the rigid body drifts
    elif on_axis or m > 0:
        verdict = MARGINAL
    else:
        verdict = STABLE
    return {"coefficients": list(coefficients), "scale_per_s": float(s), "zero_roots": m,
            "conditions": conditions, "verdict": verdict,
            "form": "Lienard-Chipart: a_n, a_(n-2), ... > 0 and H1, H3, ... > 0 "
                    "(after factoring out zero roots)"}


def assess(A: np.ndarray) -> LinearStability:
    """Eigenvalues, modes and the Hurwitz test of one state matrix ``A`` (1/s)."""
    A = np.asarray(A, dtype=float)
    if A.shape == (0, 0):
        empty = np.zeros(0, dtype=complex)
        return LinearStability(empty, empty, np.zeros(0), np.zeros(0), STABLE, empty,
                               {"coefficients": [1.0], "scale_per_s": 1.0, "zero_roots": 0,
                                "conditions": [], "verdict": STABLE})
    hurwitz = hurwitz_report(A)
    lam = np.linalg.eigvals(A)
    lam = lam[np.argsort(-lam.real, kind="stable")]
    code, _ = eigen_verdict(lam, np.asarray(hurwitz["scale_per_s"]))
    mode_lam, freq, zeta = modes(lam)
    tol = ZERO_ROOT_RATIO * hurwitz["scale_per_s"]
    return LinearStability(
        eigenvalues=lam, mode_eigenvalues=mode_lam, frequencies_hz=freq, damping_ratios=zeta,
        verdict=(STABLE, MARGINAL, UNSTABLE)[int(code)],
        marginal=lam[np.abs(lam.real) <= tol], hurwitz=hurwitz)


def assess_grid(A: np.ndarray) -> dict[str, np.ndarray]:
    """Both verdicts for a stack of state matrices (a stability map), vectorised.

    Parameters
    ----------
    A : array (..., n, n)

    Returns
    -------
    dict of arrays (...)
        ``stable_eigenvalues`` and ``stable_hurwitz`` (bool: asymptotically stable),
        ``max_real_part`` (1/s, ignoring zero eigenvalues), ``zero_roots`` (from the
        polynomial), ``scale_per_s``.
    """
    A = np.asarray(A, dtype=float)
    _, scaled, s = characteristic_polynomial(A, scaled=True)
    lam = np.linalg.eigvals(A)
    code, _ = eigen_verdict(lam, s)
    n = scaled.shape[-1] - 1
    flat = scaled.reshape(-1, n + 1)
    zeros = np.array([strip_zero_roots(a)[1] for a in flat], dtype=int)
    hurwitz = np.zeros(len(flat), dtype=bool)
    for m in np.unique(zeros):
        rows = zeros == m
        hurwitz[rows] = is_hurwitz(flat[rows, : n + 1 - m]) & (m == 0)
    tol = ZERO_ROOT_RATIO * s[..., None]
    real = np.where(np.abs(lam) <= tol, -np.inf, lam.real)
    return {"stable_eigenvalues": code == 0,
            "stable_hurwitz": hurwitz.reshape(scaled.shape[:-1]),
            "max_real_part": real.max(axis=-1),
            "zero_roots": zeros.reshape(scaled.shape[:-1]), "scale_per_s": s}
