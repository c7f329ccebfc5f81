"""Seemann-Hetzler eq. 13 (characteristic polynomial), shared by the stability tests."""

from __future__ import annotations

import numpy as np


def eq13(J, m, c1, c2, d1, d2, b, N, rho):
    """Seemann-Hetzler eq. 13, typed in term by term."""
    w1, w2 = np.sqrt(c1 / J), np.sqrt(c2 / m)
    D1, D2 = d1 / (2 * J * w1), d2 / (2 * m * w2)
    return np.array([
        np.ones_like(w1),
        (J * rho * N + 2 * rho * N * b**2 * m + 2 * D1 * w1 * J * m + 2 * J * D2 * w2 * m)
        / (J * m),
        (4 * rho * N * b**2 * D2 * w2 * m + w1**2 * J * m + 4 * D1 * w1 * J * D2 * w2 * m
         + 2 * D1 * w1 * J * rho * N + w2**2 * m * J) / (J * m),
        (w1**2 * J * rho * N + 2 * w2**2 * m * rho * N * b**2 + 2 * w1**2 * J * D2 * w2 * m
         + 2 * w2**2 * m * D1 * w1 * J) / (J * m),
        w1**2 * w2**2,
    ])
