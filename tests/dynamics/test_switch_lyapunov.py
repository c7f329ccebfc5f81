"""Switch-law Lyapunov spectra (engine steps, saltation matrices) against closed forms.

- The Coulomb 1-DOF stick-slip cycle: Floquet exponents exactly (0, -inf) (every
  perturbation ends on the stick constraint; the flow direction survives).
- Steady sliding: the exponents are the real parts of the linearisation's roots (Coulomb:
  -c / (2 m); Stribeck on the Seemann-Hetzler 2-DOF: the roots of their eq. 13 at the
  law's slope).
- Liouville across switches: the sum equals the fitted growth of int tr J dt + sum log
  |det S| (finite through reversals, -inf from a stick onset on).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from seemann_hetzler import eq13

from groanlab.cli import main
from groanlab.dynamics.stability import stability
from groanlab.dynamics.switch_lyapunov import switch_lyapunov
from groanlab.errors import ParameterError
from groanlab.models import preset


def test_coulomb_one_dof_stick_slip_cycle_has_spectrum_zero_and_minus_infinity():
    # defaults only: settled transient, run until converged
    s = switch_lyapunov(preset("minimal-1dof"))
    assert s.stopped_by == "converged"
    assert not np.any(np.isnan(s.exponents))
    assert s.exponents[0] == pytest.approx(0.0, abs=0.02)
    assert s.uncertainties[0] <= 0.05 * 0.1
    assert s.exponents[1] == -np.inf
    data = s.to_dict()
    assert data["collapsed_dimensions"] == 1 and data["exponents"][1] == -np.inf
    # a stick onset annihilates the volume: Liouville's right-hand side is -inf too
    assert s.jacobian_trace_mean == -np.inf and s.sum == -np.inf
    assert any("stick onsets" in n and not n.startswith("0 ") for n in s.notes)


def test_coulomb_steady_sliding_exponents_are_minus_c_over_2m():
    # fast belt: the mass never sticks; Coulomb adds no slope: -c / (2 m) twice
    model = preset("minimal-1dof", V=1.0, c=20.0)
    p = model.params
    s = switch_lyapunov(model)
    assert s.stopped_by == "converged"
    np.testing.assert_allclose(s.exponents, [-p["c"] / (2 * p["m"])] * 2, rtol=1e-4)
    assert s.sum == pytest.approx(-p["c"] / p["m"], rel=1e-4)
    assert s.sum == pytest.approx(s.jacobian_trace_mean, rel=1e-6)
    assert any(n.startswith("0 stick onsets") for n in s.notes)


def test_stribeck_steady_sliding_matches_seemann_hetzler_eq13():
    # Stribeck on the 2-DOF of Seemann & Hetzler, stable sliding (slope above -d2 / N):
    # the exponents are Re of the roots of their characteristic polynomial (eq. 13)
    model = preset("seemann-hetzler-2dof", friction="stribeck", c_mu=0.02)
    p = model.params
    v = model.conditions()["sliding_speed"]
    rho = -(p["mu_H"] - p["mu_G"]) * p["c_mu"] * np.exp(-p["c_mu"] * v)
    names = ("J", "m", "c1", "c2", "d1", "d2", "b", "N")
    expected = np.sort(np.roots(eq13(**{k: p[k] for k in names}, rho=rho)).real)[::-1]
    q0 = 1.001 * np.asarray(stability(model).q0)  # beside the sliding equilibrium
    s = switch_lyapunov(model, x0=np.concatenate([q0, np.zeros(2)]))
    assert s.stopped_by == "converged"
    np.testing.assert_allclose(s.exponents, expected, rtol=1e-4)
    assert s.sum == pytest.approx(expected.sum(), rel=1e-4)


def test_reversals_without_stick_keep_liouville_with_saltation_determinants():
    # no belt, a large start: the mass reverses at every turning point (|k x| > mu_s N
    # there) and has not stuck yet within 2 s; each reversal's saltation matrix changes the
    # volume by n.f+ / n.f-, and the sum of the exponents must follow
    model = preset("minimal-1dof", V=0.0)
    s = switch_lyapunov(model, x0=[0.05, 0.0], transient=0.0, duration=2.0, dt=0.01)
    assert np.all(np.isfinite(s.exponents))
    assert any(n.startswith("0 stick onsets") for n in s.notes)
    mode_changes = int(next(n for n in s.notes if "saltation" in n).split(" mode ")[0]
                       .split()[-1])
    assert mode_changes >= 20
    assert abs(s.jacobian_trace_mean + model.params["c"] / model.params["m"]) > 1e-3
    assert s.sum == pytest.approx(s.jacobian_trace_mean, rel=1e-6, abs=1e-8)


def test_switch_lyapunov_refuses_smooth_laws_and_the_cli_uses_it(capsys):
    with pytest.raises(ParameterError, match="smooth"):
        switch_lyapunov(preset("minimal-1dof", friction="linear"), duration=1.0)
    assert main(["lyapunov", "minimal-1dof", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["exponents"][1] is None and data["collapsed_dimensions"] == 1
    assert data["stopped_by"] == "converged" and abs(data["exponents"][0]) <= 0.02
    assert data["verdict"] == "regular"
    # the maximal exponent alone: the flow direction never collapses; the zero band has
    # its floor (every other exponent is gone)
    assert main(["lyapunov", "minimal-1dof", "--max-only", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["exponents"]) == 1 and abs(data["exponents"][0]) <= 0.02
    assert data["verdict"] == "regular" and data["zero_band"] == pytest.approx(1e-4)
