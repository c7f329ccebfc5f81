"""Linear stability of steady sliding, for choosing bursty-groan parameters.

Linearised about steady sliding at ``v_rel = v_drive``, ``R = mu(v_rel) N`` adds
``-rho N B w^T`` to the damping matrix (``rho = d mu_slip / d u`` at the drive speed):
``M q'' + (C - rho N B w^T) q' + K q = 0``. The growth rate is the largest real part of
the eigenvalues of that system (1/s; > 0: steady sliding unstable).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from groanlab.testbench.laws import SwitchLaw
from groanlab.testbench.topologies import Topology


def growth_rate(topo: Topology, law: SwitchLaw, normal_force: float | None = None,
                damping_scale: float = 1.0) -> float:
    """Largest real part (1/s) of the sliding state's eigenvalues, rigid modes excluded."""
    N = topo.normal_force if normal_force is None else normal_force
    rho = law.slope(abs(topo.v_drive))
    n = topo.n
    C = damping_scale * topo.C - rho * N * np.outer(topo.B, topo.w)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(topo.M, topo.K)
    A[n:, n:] = -np.linalg.solve(topo.M, C)
    lam = np.linalg.eigvals(A)
    lam = lam[np.abs(lam) > 1e-9 * max(1.0, np.max(np.abs(lam)))]
    return float(np.max(lam.real))


def marginal_damping_scale(topo: Topology, law: SwitchLaw, normal_force: float | None = None
                           ) -> float:
    """Factor on every damper that makes steady sliding marginally stable at ``normal_force``."""
    def f(s):
        return growth_rate(topo, law, normal_force, s)
    lo, hi = 1e-6, 1.0
    while f(hi) > 0:
        hi *= 2.0
    return float(brentq(f, lo, hi, xtol=1e-10)) if f(lo) > 0 else lo
