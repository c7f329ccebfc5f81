"""Linear stability from matrices: characteristic polynomial, Hurwitz, modes, stuck system."""

from __future__ import annotations

import numpy as np
import pytest
from seemann_hetzler import eq13

from groanlab.dynamics.linear import (
    effective_damping,
    modes,
    sliding_matrix,
    state_matrix,
    steady_state,
    stuck_matrices,
)
from groanlab.dynamics.polynomial import (
    characteristic_polynomial,
    hurwitz_determinants,
    is_hurwitz,
    lienard_chipart,
)
from groanlab.dynamics.verdict import MARGINAL, STABLE, UNSTABLE, assess, assess_grid
from groanlab.errors import ParameterError


def seemann_hetzler_matrices(J, m, c1, c2, d1, d2, b, N, rho):
    """Disc ``J a'' + d1 a' + c1 a = -2 b R``, pad ``m x'' + d2 x' + c2 x = R``, q = (a, x).

    ``v_rel = b (a' + psi') - x'``: w = (b, -1), B = (-2 b, 1) (two pads on one disc).
    """
    M = np.diag([J, m])
    C = np.diag([d1, d2])
    K = np.diag([c1, c2])
    W = np.array([[b, -1.0]])
    B = np.array([[-2 * b, 1.0]])
    return sliding_matrix(M, C, K, W, B, np.array([N]), np.array([rho]))


def random_sh_parameters(rng, size):
    return dict(J=rng.uniform(0.5, 5, size), m=rng.uniform(0.2, 3, size),
                c1=rng.uniform(1e3, 1e5, size), c2=rng.uniform(1e4, 1e6, size),
                d1=rng.uniform(0, 100, size), d2=rng.uniform(0, 50, size),
                b=rng.uniform(0.05, 0.3, size), N=rng.uniform(100, 5000, size),
                rho=rng.uniform(-0.05, 0.05, size))


def test_characteristic_polynomial_matches_eq13_term_by_term():
    rng = np.random.default_rng(13)
    for _ in range(50):
        p = {k: float(v) for k, v in random_sh_parameters(rng, None).items()}
        ours = characteristic_polynomial(seemann_hetzler_matrices(**p))
        np.testing.assert_allclose(ours, eq13(**p), rtol=1e-9)


def test_polynomial_is_built_from_the_matrix_and_matches_eigenvalues_for_random_matrices():
    A = np.random.default_rng(1).normal(size=(500, 6, 6))
    ours = characteristic_polynomial(A)
    reference = np.array([np.poly(np.linalg.eigvals(a)) for a in A]).real
    np.testing.assert_allclose(ours, reference, rtol=1e-9, atol=1e-9)


def test_hurwitz_determinant_of_the_quartic_and_the_misprint_in_eq14():
    # (lambda + 1)^4 = lambda^4 + 4 lambda^3 + 6 lambda^2 + 4 lambda + 1: every root at -1.
    a0, a1, a2, a3, a4 = 1.0, 4.0, 6.0, 4.0, 1.0
    H3 = hurwitz_determinants(np.array([a0, a1, a2, a3, a4]))[2]
    assert H3 == pytest.approx(a1 * a2 * a3 - a0 * a3**2 - a1**2 * a4) == 64.0
    printed = a1 * a2 * a3 - a0 * a3**2 - a1**2 * a2  # eq. 14 as printed: A2 for A4
    assert printed == -16.0  # would call a polynomial with all roots at -1 unstable


def test_eq14_as_printed_disagrees_with_eigenvalues_and_the_corrected_form_does_not():
    rng = np.random.default_rng(14)
    p = random_sh_parameters(rng, 3000)
    A = np.stack([seemann_hetzler_matrices(**{k: v[i] for k, v in p.items()})
                  for i in range(3000)])
    a = eq13(**p).T
    stable = np.linalg.eigvals(A).real.max(axis=-1) < 0
    a0, a1, a2, a3, a4 = a.T
    printed = (a0 > 0) & (a1 > 0) & (a2 > 0) & (a4 > 0) & (
        a1 * a2 * a3 - a0 * a3**2 - a1**2 * a2 > 0)
    corrected = (a0 > 0) & (a1 > 0) & (a2 > 0) & (a4 > 0) & (
        a1 * a2 * a3 - a0 * a3**2 - a1**2 * a4 > 0)
    assert np.array_equal(corrected, stable)
    assert np.count_nonzero(printed != stable) > 50  # 93 of 3000 with this seed
    assert 0.1 < stable.mean() < 0.9  # both verdicts are exercised


def test_hurwitz_equals_eigenvalues_on_thousands_of_random_three_dof_oscillators():
    rng = np.random.default_rng(5)
    n_sets, n = 4000, 3
    masses = rng.uniform(0.1, 10, (n_sets, n))
    M = np.einsum("bi,ij->bij", masses, np.eye(n))
    springs = rng.uniform(1e2, 1e6, (n_sets, n + 1))
    dampers = rng.uniform(0, 20, (n_sets, n + 1))

    def chain(values):
        X = np.zeros((n_sets, n, n))
        for i in range(n):
            X[:, i, i] = values[:, i] + values[:, i + 1]
            if i + 1 < n:
                X[:, i, i + 1] = X[:, i + 1, i] = -values[:, i + 1]
        return X

    W = rng.normal(size=(n_sets, 1, n))
    B = -W + 0.3 * rng.normal(size=(n_sets, 1, n))
    A = sliding_matrix(M, chain(dampers), chain(springs), W, B,
                       rng.uniform(10, 1000, (n_sets, 1)), rng.uniform(-0.1, 0.05, (n_sets, 1)))
    grid = assess_grid(A)
    clear = np.abs(grid["max_real_part"]) > 1e-6 * grid["scale_per_s"]
    assert clear.mean() > 0.99
    assert np.array_equal(grid["stable_hurwitz"][clear], grid["stable_eigenvalues"][clear])
    assert 0.1 < grid["stable_eigenvalues"].mean() < 0.9


@pytest.mark.parametrize("alpha, F, c", [(0.5, 10.0, 6.0), (0.5, 10.0, 4.0), (2.0, 30, 59.0)])
def test_minimal_one_dof_is_stable_iff_alpha_F_below_c(alpha, F, c):
    # M x'' + c x' + k x = [mu_s - alpha (V - x')] F: v_rel = V - x', w = -1, B = +1.
    A = sliding_matrix(np.array([[1.0]]), np.array([[c]]), np.array([[1e4]]),
                       np.array([[-1.0]]), np.array([[1.0]]), np.array([F]),
                       np.array([-alpha]))
    result = assess(A)
    assert result.stable == (alpha * F < c)
    assert result.agree
    assert result.damping_ratios[0] == pytest.approx((c - alpha * F) / (2 * np.sqrt(1e4)))


def test_modes_of_a_damped_oscillator():
    m, k, c = 2.0, 8e4, 12.0
    result = assess(state_matrix(np.array([[m]]), np.array([[c]]), np.array([[k]])))
    zeta = c / (2 * np.sqrt(k * m))
    assert result.frequencies_hz[0] == pytest.approx(np.sqrt(k / m) * np.sqrt(1 - zeta**2)
                                                     / (2 * np.pi))
    assert result.damping_ratios[0] == pytest.approx(zeta)
    assert result.verdict == STABLE and result.agree
    conditions = {c["name"]: c["value"] for c in result.hurwitz["conditions"]}
    assert conditions["a2"] == pytest.approx(k / m) and conditions["H1"] == pytest.approx(c / m)


def test_rigid_body_mode_is_marginally_stable_by_both_routes():
    # Two masses joined by a spring, one of them damped to ground: one zero eigenvalue.
    M = np.diag([1.0, 3.0])
    K = np.array([[1e4, -1e4], [-1e4, 1e4]])
    C = np.diag([5.0, 0.0])
    result = assess(state_matrix(M, C, K))
    assert result.verdict == MARGINAL and result.hurwitz["verdict"] == MARGINAL
    assert result.hurwitz["zero_roots"] == 1 and len(result.marginal) == 1
    assert abs(result.marginal[0]) < 1e-6
    # without any damper the rigid body drifts: a double zero root with a Jordan block
    free = assess(state_matrix(M, 0 * C, K))
    assert free.hurwitz["zero_roots"] == 2 and free.hurwitz["verdict"] == UNSTABLE


def test_steady_state_with_a_singular_stiffness():
    K = np.array([[1e4, -1e4], [-1e4, 1e4]])
    q0 = steady_state(K, np.array([5.0, -5.0]))
    np.testing.assert_allclose(K @ q0, [5.0, -5.0], atol=1e-9)
    with pytest.raises(ParameterError, match="rigid-body"):
        steady_state(K, np.array([5.0, 5.0]))


def test_stuck_system_of_two_masses_moves_as_one():
    m1, m2, k1, k2 = 1.0, 3.0, 1e4, 3e4
    M, K, C = np.diag([m1, m2]), np.diag([k1, k2]), np.zeros((2, 2))
    Ms, Cs, Ks = stuck_matrices(M, C, K, np.array([[1.0, -1.0]]), np.array([[-1.0, 1.0]]))
    result = assess(state_matrix(Ms, Cs, Ks))
    assert result.frequencies_hz[0] == pytest.approx(np.sqrt((k1 + k2) / (m1 + m2)) / (2 * np.pi))


def test_effective_damping_adds_the_friction_slope():
    C = effective_damping(np.zeros((1, 1)), np.array([[-1.0]]), np.array([[1.0]]),
                          np.array([10.0]), np.array([-0.5]))
    assert C[0, 0] == pytest.approx(-5.0)


def test_modes_count_conjugate_pairs_once():
    lam, freq, zeta = modes(np.array([-1 + 10j, -1 - 10j, -3.0]))
    assert len(lam) == 2 and freq[0] == 0 and freq[1] == pytest.approx(10 / (2 * np.pi))
    assert zeta[0] == pytest.approx(1.0)


def test_lienard_chipart_condition_names_for_a_quartic():
    assert list(lienard_chipart(np.array([1.0, 4, 6, 4, 1]))) == ["a0", "a4", "a2", "H1", "H3"]
    assert is_hurwitz(np.array([1.0, 4, 6, 4, 1]))
    assert not is_hurwitz(np.array([1.0, -1, 6, 4, 1]))


def test_bad_matrices_raise():
    with pytest.raises(ParameterError):
        characteristic_polynomial(np.ones((2, 3)))
    with pytest.raises(ParameterError):
        characteristic_polynomial(np.full((2, 2), np.nan))
    with pytest.raises(ParameterError, match="singular"):
        state_matrix(np.zeros((1, 1)), np.eye(1), np.eye(1))
