"""The test bench's generator against closed forms and against the presets' own matrices."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from groanlab.errors import ParameterError
from groanlab.models import friction
from groanlab.models.presets import PRESETS, preset
from groanlab.testbench.generator import generate
from groanlab.testbench.laws import LAW_PARAMS, switch_law
from groanlab.testbench.topologies import TOPOLOGIES, scaled_params, topology

PKG = Path(__file__).resolve().parents[2] / "groanlab" / "testbench"

#: Topology -> non-default parameters, so the comparison is not only of the defaults.
CHANGED = {"minimal-1dof": {"k": 3e4, "c": 2.5, "V": 2e-3},
           "caliper-disc-2dof": {"k1": 1e6, "k2": 2e5, "F": 25.0, "m2": 7.0},
           "seemann-hetzler-2dof": {"J": 0.9, "d1": 30.0, "v_car": 0.05},
           "wei-4dof": {"F_N": 1200.0, "k3": 3e5, "V": 0.04}}


def test_the_bench_imports_neither_engine_nor_models_nor_analysis():
    allowed = {"groanlab.errors", "groanlab._util", "groanlab.recording", "groanlab.io",
               "groanlab.testbench"}
    bad = []
    for path in PKG.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
            bad += [f"{path.name}: {n}" for n in names if n.startswith("groanlab")
                    and not any(n == a or n.startswith(a + ".") for a in allowed)]
    assert not bad, bad


@pytest.mark.parametrize("name", list(TOPOLOGIES))
@pytest.mark.parametrize("changed", [False, True])
def test_matrices_equal_the_presets(name, changed):
    params = CHANGED[name] if changed else {}
    mine = topology(name, params)
    model = preset(name, friction="coulomb", **params)
    contact = model.contacts[0]
    np.testing.assert_allclose(mine.M, model.M, rtol=1e-14)
    np.testing.assert_allclose(mine.C, model.C, rtol=1e-14)
    np.testing.assert_allclose(mine.K, model.K, rtol=1e-14)
    np.testing.assert_allclose(mine.w, contact.w, rtol=1e-14)
    np.testing.assert_allclose(mine.B, contact.B, rtol=1e-14)
    assert mine.v_drive == pytest.approx(contact.v_drive, rel=1e-14)
    assert mine.normal_force == pytest.approx(contact.normal_force, rel=1e-14)
    np.testing.assert_allclose(mine.pad, model.sensors["pad_accel"].a, rtol=1e-14)
    # undamped natural frequencies of both: independent eigen-solutions of the same physics
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(model.M, model.K)).real)
    np.testing.assert_allclose(mine.stuck_natural_frequencies(),
                               np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi), rtol=1e-10,
                               atol=1e-9)


@pytest.mark.parametrize("name", list(TOPOLOGIES))
def test_defaults_are_the_presets_defaults(name):
    assert TOPOLOGIES[name][1] == {p.name: p.default for p in PRESETS[name].params}


@pytest.mark.parametrize("law", list(LAW_PARAMS))
def test_laws_use_the_preset_names_and_agree_with_them(law):
    assert LAW_PARAMS[law] == friction.LAWS[law].param_names
    coefficients = {"coulomb": {"mu_s": 0.6, "mu_k": 0.4},
                    "stribeck": {"mu_H": 0.6, "mu_G": 0.35, "c_mu": 800.0}}[law]
    u = np.linspace(1e-6, 5e-3, 50)
    np.testing.assert_allclose(switch_law(law, coefficients).mu_slip(u),
                               friction.mu(law, u, **coefficients), rtol=1e-14)


def test_bad_law_coefficients_are_refused():
    with pytest.raises(ParameterError, match="exceeds"):
        switch_law("coulomb", {"mu_s": 0.3, "mu_k": 0.4})
    with pytest.raises(ParameterError, match="no parameter"):
        topology("minimal-1dof", {"mass": 1.0})


def test_one_dof_coulomb_period_is_the_closed_form():
    """Undamped mass on a belt: stick 2 delta / V, slip (pi + 2 atan(V / (w delta))) / w."""
    m, k, F, V = 5.0, 1e4, 10.0, 1e-3
    run = generate("minimal-1dof", coefficients={"mu_s": 0.6, "mu_k": 0.4},
                   params={"c": 0.0}, duration=3.0, fs=1000.0, transient=0.3)
    delta, w = 0.2 * F / k, np.sqrt(k / m)
    stick, slip = 2 * delta / V, (np.pi + 2 * np.arctan(V / (w * delta))) / w
    assert run.truth.stick_slip_frequency_hz == pytest.approx(1 / (stick + slip), rel=1e-9)
    inner = [b - a for a, b in run.truth.stick_intervals if 0 < a and b < 3.0]
    np.testing.assert_allclose(inner, stick, rtol=1e-9)
    # in stick the constraint force stays within mu_s N, and the pad moves with the belt
    assert np.all(np.abs(run.friction_force[run.stick]) <= 0.6 * F * (1 + 1e-9))
    np.testing.assert_allclose(run.rel_vel[run.stick], 0.0, atol=1e-12)


def test_scaling_makes_every_frequency_time_times_higher():
    base = {"m1": 5.0, "m2": 5.0, "k1": 1e6, "k2": 2e5, "c1": 1.0, "c2": 1.0,
            "v_belt": 1e-3, "F": 25.0}
    co = {"mu_s": 0.6, "mu_k": 0.4}
    slow = generate("caliper-disc-2dof", coefficients=co, params=base, duration=2.0,
                    fs=4000.0, transient=0.5)
    fast = generate("caliper-disc-2dof", coefficients=co, duration=1.0, fs=8000.0,
                    transient=0.25,
                    params=scaled_params("caliper-disc-2dof", base, time=2.0, length=0.5))
    assert fast.truth.stick_slip_frequency_hz == pytest.approx(
        2 * slow.truth.stick_slip_frequency_hz, rel=1e-7)
    assert fast.truth.stick_fraction == pytest.approx(slow.truth.stick_fraction, abs=1e-6)
    # accelerations scale by length * time**2 = 2
    assert fast.truth.pad_accel_rms_m_s2 == pytest.approx(
        2 * slow.truth.pad_accel_rms_m_s2, rel=1e-3)


def test_seemann_hetzler_stick_force_bounded_and_breakaway_at_the_limit():
    run = generate("seemann-hetzler-2dof", law="stribeck",
                   coefficients={"mu_H": 0.6, "mu_G": 0.4, "c_mu": 20.0}, duration=0.3,
                   fs=20000.0, transient=0.2)
    N = 3000.0
    assert run.truth.groan and 0.5 < run.truth.stick_fraction < 1
    assert np.all(np.abs(run.friction_force[run.stick]) <= 0.6 * N * (1 + 1e-7))
    # the friction force is continuous at breakaway (Stribeck: mu(0+) = mu_H): on both
    # sides of each breakaway (one sample, 50 us) it is near mu_H N
    k = np.flatnonzero(run.stick[:-1] & ~run.stick[1:])
    assert k.size >= 8
    np.testing.assert_allclose(np.abs(run.friction_force[k]), 0.6 * N, rtol=0.02)
    np.testing.assert_allclose(np.abs(run.friction_force[k + 1]), 0.6 * N, rtol=0.02)


def test_bursty_groan_bursts_at_the_modulation_rate():
    m, k, V, cmuV = 5.0, 1e4, 1e-3, 2.0
    c_mu = cmuV / V
    slope = 0.2 * c_mu * np.exp(-cmuV)
    N0 = 0.4 * 2 * np.sqrt(k * m) / slope
    run = generate("minimal-1dof", law="stribeck",
                   coefficients={"mu_H": 0.6, "mu_G": 0.4, "c_mu": c_mu},
                   params={"m": m, "k": k, "c": slope * N0, "F": N0, "V": V},
                   duration=12.0, fs=500.0, transient=4.0, burst_rate_hz=0.25)
    assert run.truth.groan and len(run.truth.episodes) == 3
    assert run.truth.burst_rate_hz == pytest.approx(0.25, rel=0.05)
    # between bursts the contact slides: no stick outside the episodes (plus one cycle)
    period = 1 / run.truth.stick_slip_frequency_hz
    for a, _b in run.truth.stick_intervals:
        assert any(s - period <= a <= e + period for s, e in run.truth.episodes)


def test_steady_sliding_never_sticks():
    run = generate("caliper-disc-2dof", coefficients={"mu_s": 0.6, "mu_k": 0.4},
                   params={"k1": 1e6, "k2": 2e5, "F": 25.0, "c1": 50.0, "c2": 50.0},
                   duration=1.0, fs=2000.0, transient=0.0, start="sliding", kick=2e-4)
    assert not run.truth.groan and run.truth.stick_fraction == 0.0
    assert run.truth.stick_slip_frequency_hz is None and np.all(run.rel_vel > 0)


def test_sliding_growth_rate_is_the_one_dof_closed_form():
    """m x'' + (c + rho N) x' + k x = 0: real part -(c + rho N) / (2 m), rho = d mu / d u."""
    from groanlab.testbench.sliding import growth_rate, marginal_damping_scale
    law = switch_law("stribeck", {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 2000.0})
    topo = topology("minimal-1dof", {"c": 30.0, "F": 5.0})
    rho = law.slope(1e-3)
    assert rho == pytest.approx(-0.2 * 2000.0 * np.exp(-2.0))
    assert growth_rate(topo, law) == pytest.approx(-(30.0 + rho * 5.0) / (2 * 5.0), rel=1e-9)
    assert marginal_damping_scale(topo, law) * 30.0 == pytest.approx(-rho * 5.0, rel=1e-8)


def test_bad_generator_input_is_a_parameter_error():
    with pytest.raises(ParameterError, match="start"):
        generate("minimal-1dof", coefficients={"mu_s": 0.6, "mu_k": 0.4}, duration=0.1,
                 fs=100.0, start="moving")
    with pytest.raises(ParameterError, match="burst_rate_hz"):
        generate("minimal-1dof", coefficients={"mu_s": 0.6, "mu_k": 0.4}, duration=0.1,
                 fs=100.0, burst_rate_hz=-1.0)
    with pytest.raises(ParameterError, match="topology"):
        generate("belt", coefficients={}, duration=0.1, fs=100.0)


@pytest.mark.parametrize(("law", "coefficients"), [
    ("coulomb", {"mu_s": 0.6, "mu_k": 0.4}),
    ("stribeck", {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 1000.0})])
def test_bench_and_engine_agree_on_the_rig(law, coefficients):
    """Two independent integrators of one preset: groanlab's engine and the test bench."""
    from groanlab.engine.simulate import simulate
    params = {"k1": 1e6, "k2": 2e5, "F": 25.0}
    sim = simulate(preset("caliper-disc-2dof", friction=law, **params, **coefficients),
                   duration=4.0, fs=10000.0, transient=1.0)
    engine = sim.meta["simulation"]["features"]
    bench = generate("caliper-disc-2dof", law=law, coefficients=coefficients, params=params,
                     duration=3.0, fs=10000.0, transient=1.0).truth
    assert bench.stick_slip_frequency_hz == pytest.approx(engine["stick_slip_frequency_hz"],
                                                          rel=1e-5)
    assert bench.stick_fraction == pytest.approx(engine["stick_fraction"], abs=2e-4)
