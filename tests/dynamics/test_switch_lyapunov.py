"""Coulomb (switch-model) Lyapunov spectra with saltation matrices: (0, -inf), no NaN."""

from __future__ import annotations

import json

import numpy as np
import pytest

from groanlab.cli import main
from groanlab.dynamics.switch_lyapunov import switch_lyapunov
from groanlab.errors import ParameterError
from groanlab.models import preset


def test_coulomb_one_dof_stick_slip_cycle_has_spectrum_zero_and_minus_infinity():
    # A stick-slip limit cycle: the flow direction keeps exponent 0; the direction across
    # the stick constraint is annihilated at every stick onset (the stuck system has one
    # DOF fewer), which the method reports as -inf, not NaN.
    s = switch_lyapunov(preset("minimal-1dof"), duration=4.0, transient=2.0)
    assert not np.any(np.isnan(s.exponents))
    assert s.exponents[0] == pytest.approx(0.0, abs=1e-6)
    assert s.exponents[1] == -np.inf
    assert s.to_dict()["collapsed_dimensions"] == 1
    assert "stick onsets" in s.notes[1] and not s.notes[1].startswith("0 ")


def test_sliding_without_stick_keeps_every_direction():
    # fast belt: the mass never sticks; Coulomb adds no slope, so the exponents are the
    # real parts of the damped oscillator's eigenvalues, -c / (2 m) twice
    model = preset("minimal-1dof", V=1.0, c=20.0)
    q0 = model.params["mu_k"] * model.params["F"] / model.params["k"]
    s = switch_lyapunov(model, duration=8.0, x0=[q0 * 1.01, 0.0])
    # a rotating pair: each exponent converges like log(eccentricity) / T, their sum exactly
    np.testing.assert_allclose(s.exponents, [-2.0, -2.0], atol=0.5)
    assert s.sum == pytest.approx(-4.0, rel=1e-6)
    assert s.sum == pytest.approx(s.jacobian_trace_mean, rel=1e-6)
    assert "0 stick onsets" in s.notes[1]


def test_switch_lyapunov_refuses_smooth_laws_and_the_cli_uses_it(capsys):
    with pytest.raises(ParameterError, match="smooth"):
        switch_lyapunov(preset("minimal-1dof", friction="linear"), duration=1.0)
    assert main(["lyapunov", "minimal-1dof", "--duration", "2", "--transient", "1",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["exponents"][1] is None and data["collapsed_dimensions"] == 1
