"""Friction laws: formulas, slopes, conventions and parameter checks."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.errors import ParameterError
from groanlab.models.friction import LAWS, dmu_dv, law_spec, mu

V = np.array([-0.3, -0.02, -1e-4, 1e-4, 0.003, 0.02, 0.3])


@pytest.mark.parametrize("name", list(LAWS))
def test_laws_are_odd_and_slopes_match_finite_differences(name):
    assert np.allclose(mu(name, -V), -mu(name, V))
    h = 1e-7
    numeric = (mu(name, V + h) - mu(name, V - h)) / (2 * h)
    assert np.allclose(dmu_dv(name, V), numeric, rtol=1e-5, atol=1e-6)


def test_formulas_at_printed_points():
    # Wei eq. 4 with the paper's values: mu -> mu_k / xi = mu_s for small v > 0 (before tanh)
    v = 0.5
    expected = 0.39 * (1 + (1 / 0.65 - 1) * np.exp(-2 * v)) * np.tanh(50 * v)
    assert mu("tanh-exp", v) == pytest.approx(expected, rel=1e-14)
    # Stribeck eq. 9 decays from mu_H to mu_G (convention c_mu >= 0)
    assert mu("stribeck", 1e-12, mu_H=0.6, mu_G=0.4, c_mu=20) == pytest.approx(0.6)
    assert mu("stribeck", 10.0, mu_H=0.6, mu_G=0.4, c_mu=20) == pytest.approx(0.4)
    assert mu("stribeck", 0.05, mu_H=0.6, mu_G=0.4, c_mu=20) == pytest.approx(
        0.2 * np.exp(-1.0) + 0.4, rel=1e-14)
    # Coulomb slides at mu_k; the stick force is the constraint (mu(0) = 0)
    assert mu("coulomb", [-1.0, 0.0, 2.0]).tolist() == [-0.4, 0.0, 0.4]
    # linear: mu_s - alpha v outside the steep segment, continuous at v_eps
    c = {"mu_s": 0.6, "alpha": 100.0, "v_eps": 1e-4}
    assert mu("linear", 1e-3, **c) == pytest.approx(0.5)
    assert mu("linear", 1e-4 - 1e-15, **c) == pytest.approx(mu("linear", 1e-4, **c), abs=1e-9)
    assert mu("linear", 0.01, **c) == 0.0  # clipped at 0 beyond mu_s / alpha


def test_stick_thresholds_are_documented_values():
    wei = law_spec("tanh-exp")
    assert wei.stick_threshold(wei.coefficients(wei.defaults())) == pytest.approx(2 / 50)
    lin = law_spec("linear")
    assert lin.stick_threshold(lin.coefficients(lin.defaults())) == lin.defaults()["v_eps"]
    assert law_spec("coulomb").kind == "switch" and law_spec("stribeck").kind == "switch"


def test_bad_coefficients_name_the_parameter():
    with pytest.raises(ParameterError, match="mu_k"):
        mu("coulomb", 0.1, mu_s=0.3, mu_k=0.5)
    with pytest.raises(ParameterError, match="sigma"):
        mu("tanh-exp", 0.1, sigma=0.0)
    with pytest.raises(ParameterError, match="c_mu"):
        mu("stribeck", 0.1, c_mu=-1.0)
    with pytest.raises(ParameterError, match="mu_x"):
        mu("coulomb", 0.1, mu_x=1.0)
    with pytest.raises(ParameterError, match="unknown friction law 'lugre'"):
        mu("lugre", 0.1)


def test_fast_tanh_matches_libm_tanh_to_round_off():
    from groanlab.models.friction import fast_tanh

    x = np.concatenate([np.linspace(-40.0, 40.0, 400_001), np.geomspace(1e-300, 1.0, 2000),
                        -np.geomspace(1e-300, 1.0, 2000), np.linspace(-1.0, 1.0, 200_001),
                        np.nextafter(1.0, [0.0, 2.0]), [0.0, -0.0, np.inf, -np.inf]])
    ours = np.array([fast_tanh(v) for v in x])
    exact = np.tanh(x)
    assert np.max(np.abs(ours - exact)) <= 2.3e-16
    near = np.abs(x) <= 1.0  # the polynomial: relative error, as libm's own (< 2.7e-16)
    assert np.max(np.abs(ours[near] - exact[near]) / np.maximum(np.abs(exact[near]), 1e-300)
                  ) <= 5e-16
    assert np.array_equal(np.sign(ours), np.sign(x))
    tiny = np.abs(x) < 1e-8
    assert np.array_equal(ours[tiny], x[tiny])
    assert fast_tanh(25.0) == 1.0 and fast_tanh(-25.0) == -1.0
    assert np.isnan(fast_tanh(np.nan))


def test_stribeck_slip_branch_is_continued_by_its_tangent_below_zero_speed():
    from groanlab.models.friction import STRIBECK, slip_magnitude, slip_magnitude_slope
    c = (0.6, 0.4, 11.68, 0.0)
    # u >= 0: Seemann-Hetzler eq. 9; u < 0: the tangent at 0, so no overflow far out
    assert slip_magnitude(STRIBECK, *c, 0.05) == pytest.approx(0.2 * np.exp(-0.584) + 0.4)
    assert slip_magnitude(STRIBECK, *c, -0.1) == pytest.approx(0.2 * (1 + 1.168) + 0.4)
    assert np.isfinite(slip_magnitude(STRIBECK, *c, -1e3))  # exp(11680) would be inf
    assert slip_magnitude_slope(STRIBECK, *c, -5.0) == pytest.approx(-0.2 * 11.68)
    h = 1e-9  # value and slope continuous at 0
    assert slip_magnitude(STRIBECK, *c, -h) == pytest.approx(slip_magnitude(STRIBECK, *c, h))
