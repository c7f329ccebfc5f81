"""Stability of the presets: closed forms, eq. 13, the Seemann-Hetzler map, Wei's zero mode."""

from __future__ import annotations

import numpy as np
import pytest
from seemann_hetzler import eq13

from groanlab.dynamics.polynomial import characteristic_polynomial
from groanlab.dynamics.stability import stability, stability_map
from groanlab.dynamics.verdict import MARGINAL, UNSTABLE
from groanlab.errors import ParameterError
from groanlab.models import preset


@pytest.mark.parametrize("alpha, F, c", [(0.05, 10.0, 1.0), (0.2, 10.0, 1.0),
                                         (1.0, 30.0, 29.0), (1.0, 30.0, 31.0)])
def test_minimal_1dof_linear_friction_stable_iff_alpha_F_below_c(alpha, F, c):
    model = preset("minimal-1dof", friction="linear", alpha=alpha, F=F, c=c)
    result = stability(model)
    assert result.contacts.slope[0] == pytest.approx(-alpha)
    assert result.stable == (alpha * F < c)
    assert result.sliding.agree


def test_seemann_hetzler_preset_polynomial_is_eq13():
    p = preset("seemann-hetzler-2dof").params
    rho = -0.02
    A = stability(preset("seemann-hetzler-2dof"), rho=rho).sliding
    names = ("J", "m", "c1", "c2", "d1", "d2", "b", "N")
    expected = eq13(**{k: p[k] for k in names}, rho=rho)
    np.testing.assert_allclose(A.hurwitz["coefficients"], expected, rtol=1e-9)


def test_seemann_hetzler_map_over_d1_and_rho_hurwitz_border_equals_eigenvalue_border():
    model = preset("seemann-hetzler-2dof")
    result = stability_map(model, ("d1", np.linspace(0, 100, 51)),
                           ("rho", np.linspace(-0.5, 0.1, 61)))
    assert result.agree
    assert result.border == result.border_hurwitz and len(result.border) > 40
    stable = result.stable
    assert not stable[:, 0].any() and stable[1:, -1].all()  # rho = -0.5 unstable, +0.1 stable



def test_with_tyre_damping_the_border_is_the_one_dof_pad_border():
    # Seemann-Hetzler: with d1 ~ 50 N m s/rad and b ~ 0.15 m the tyre does not matter and
    # the border is the 1-DOF one: the pad m x'' + (d2 + N rho) x' + c2 x = 0 loses its
    # damping at rho = -d2 / N.
    model = preset("seemann-hetzler-2dof")
    rho = np.linspace(-0.02, 0.0, 2001)
    result = stability_map(model, ("d1", [10.0, 50.0, 100.0]), ("rho", rho))
    expected = -model.params["d2"] / model.params["N"]
    for row in result.stable:
        first_stable = rho[np.argmax(row)]
        assert row[np.argmax(row):].all()
        assert first_stable == pytest.approx(expected, abs=2e-5)
    undamped_tyre = stability_map(model, ("d1", [0.0]), ("rho", rho))
    assert not undamped_tyre.stable.any()  # d1 = 0, rho = 0: an undamped tyre mode


def test_wei_zero_eigenvalue_is_reported_as_marginal():
    model = preset("wei-4dof")
    positive = stability(model, rho=0.05)
    assert positive.sliding.verdict == MARGINAL == positive.sliding.hurwitz["verdict"]
    assert positive.sliding.hurwitz["zero_roots"] == 1
    assert len(positive.sliding.marginal) == 1 and abs(positive.sliding.marginal[0]) < 1e-6
    own = stability(model)  # Wei's tanh-exp slope at omega = V/R is negative
    assert own.contacts.slope[0] < 0 and own.sliding.verdict == UNSTABLE == own.sliding.hurwitz[
        "verdict"]
    assert len(own.stuck.eigenvalues) == 2 * (model.n_dof - 1)
    np.testing.assert_allclose(model.K @ own.q0,
                               own.contacts.mu[0] * own.contacts.normal_force[0]
                               * model.contacts[0].B, atol=1e-9)


def test_stuck_caliper_disc_moves_as_one_body():
    model = preset("caliper-disc-2dof")
    p = model.params
    stuck = stability(model).stuck
    assert stuck.frequencies_hz[0] == pytest.approx(
        np.sqrt((p["k1"] + p["k2"]) / (p["m1"] + p["m2"])) / (2 * np.pi), rel=1e-3)


def test_polynomial_of_the_wei_matrix_matches_its_eigenvalues():
    A = np.zeros((8, 8))
    result = stability(preset("wei-4dof"), rho=0.0).sliding
    roots = result.eigenvalues
    reference = np.poly(roots).real
    ours = np.array(result.hurwitz["coefficients"])
    np.testing.assert_allclose(ours[:-1], reference[:-1], rtol=1e-8)
    assert characteristic_polynomial(A)[0] == 1.0


def test_bad_map_and_zero_speed_raise():
    model = preset("seemann-hetzler-2dof")
    with pytest.raises(ParameterError, match="no parameter"):
        stability_map(model, ("nope", [1.0]), ("rho", [0.0]))
    with pytest.raises(ParameterError, match="both"):
        stability_map(model, ("rho", [1.0]), ("rho", [0.0]))
    with pytest.raises(ParameterError, match="v_drive = 0"):
        stability(model.with_params(v_car=0.0))
