"""Lyapunov spectra of smooth-law models: steady sliding gives the linearisation's real parts."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.dynamics.model_lyapunov import model_lyapunov
from groanlab.dynamics.stability import stability
from groanlab.errors import GroanlabWarning, ParameterError
from groanlab.models import preset


def test_stable_sliding_gives_the_real_parts_of_the_sliding_eigenvalues():
    # mass on a belt with linear friction: alpha F = 1 < c = 5, sliding is stable
    model = preset("minimal-1dof", friction="linear", alpha=0.1, c=5.0, V=0.01, v_eps=1e-3)
    linear = stability(model)
    assert linear.stable
    s = model_lyapunov(model, duration=60.0, transient=2.0, x0=np.concatenate([linear.q0, [0]]))
    expected = np.sort(linear.sliding.eigenvalues.real)[::-1]  # a complex pair: Re twice
    # the fitted slope of a rotating pair's log stretch converges like 1 / T^2
    np.testing.assert_allclose(s.exponents, expected, rtol=0.01)
    assert s.sum == pytest.approx(2 * expected[0], rel=1e-6)
    assert s.sum == pytest.approx(s.jacobian_trace_mean, rel=1e-5)  # integration error


def test_wei_spectrum_sum_equals_the_mean_jacobian_trace_and_has_the_rigid_zero():
    model = preset("wei-4dof", F_N=980.0)
    s = model_lyapunov(model, duration=0.5, transient=0.5)
    assert len(s.exponents) == 8 and np.all(np.isfinite(s.exponents))
    assert s.sum == pytest.approx(s.jacobian_trace_mean, rel=1e-5)  # integration error
    p = model.params
    damping_trace = ((p["d1"] + p["c1"]) / p["J1"] + (p["c1"] + p["c2"]) / p["J2"]
                     + p["c2"] / p["J3"] + p["c3"] / p["J4"])
    assert s.jacobian_trace_mean < -damping_trace * 0.99  # friction adds damping on average


@pytest.mark.slow
@pytest.mark.parametrize("alpha, expected, tolerance", [
    (0.05, -0.25, 0.0025), (0.09, -0.05, 0.0005), (0.11, 0.0, 0.02)])
def test_linear_law_1dof_with_defaults(alpha, expected, tolerance):
    # steady sliding: Re lambda = -(c - alpha F) / (2 m); alpha = 0.11: a stick-slip cycle,
    # lambda_1 = 0 (the flow direction) and lambda_2 = the mean trace (Liouville). The
    # budget is wall time: raised so that a loaded machine does not decide the test
    model = preset("minimal-1dof", friction="linear", m=1, k=1e4, c=1, F=10, V=0.1,
                   alpha=alpha)
    s = model_lyapunov(model, budget=600.0)
    assert s.stopped_by == "converged"
    assert s.exponents[0] == pytest.approx(expected, abs=tolerance)
    if alpha < 0.1:
        assert s.exponents[1] == pytest.approx(expected, abs=tolerance)
    else:  # the stick phases contract by exp(-477) per QR interval: not a saturated -600
        assert s.exponents[1] == pytest.approx(s.jacobian_trace_mean, rel=1e-6)
        assert s.uncertainties[1] <= 0.05 * 0.1


def test_switch_laws_are_refused_and_bad_options_raise():
    with pytest.raises(ParameterError, match="exact stick"):
        model_lyapunov(preset("minimal-1dof"), duration=1.0)
    model = preset("minimal-1dof", friction="linear")
    with pytest.raises(ParameterError, match="n_exponents"):
        model_lyapunov(model, duration=1.0, n_exponents=3)
    with pytest.raises(ParameterError, match="duration"):
        model_lyapunov(model, duration=0.0)


def test_a_record_too_short_to_fit_says_so():
    model = preset("minimal-1dof", friction="linear", m=1.0, k=1e4, c=1.0, F=10.0, V=0.1,
                   alpha=0.05)
    with pytest.warns(GroanlabWarning, match="too short to fit growth rates"):
        s = model_lyapunov(model, duration=0.001, transient=0.0)
    assert not np.all(np.isfinite(s.uncertainties))
