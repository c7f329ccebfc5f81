"""Calibration: parameter recovery, uncertainty and identifiability."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from validate_rig import STRUCTURE, rig_recording, spec_text

from groanlab.errors import GroanlabError
from groanlab.validate.calibrate import (
    chosen_metrics,
    fit,
    identifiability,
    parse_fit,
    physical_params,
    write_fitted_spec,
)
from groanlab.validate.compare import validate_model
from groanlab.validate.spec import load_spec, with_overrides

DELTA_MU = STRUCTURE["mu_s"] - STRUCTURE["mu_k"]


def test_parse_fit_and_combinations():
    k1, dmu = parse_fit(["k1=5000:20000", "delta_mu=0.05:0.5:0.3"])
    assert (k1.name, k1.lower, k1.upper, k1.start) == ("k1", 5000.0, 20000.0, None)
    assert dmu.start == 0.3
    for bad in ("k1", "k1=5:1", "k1=a:b", "k1=1:2:3:4"):
        with pytest.raises(GroanlabError, match=r"^fit ") as err:
            parse_fit([bad])
        assert err.value.parameters == ("fit",)
    with pytest.raises(GroanlabError, match="named twice"):
        parse_fit(["k1=1:2", "k1=2:3"])
    base = {"mu_s": 0.6, "mu_k": 0.4, "mu_H": 0.5, "mu_G": 0.3}
    assert physical_params({"delta_mu": 0.25, "k1": 3.0}, base, "coulomb") == {
        "mu_s": 0.65, "k1": 3.0}
    assert physical_params({"delta_mu": 0.1}, base, "stribeck") == {"mu_H": 0.4}


def test_identifiability_of_known_jacobians():
    theta = np.array([2.0, 4.0])
    # independent columns: 1-sigma = 1/|column| for orthogonal columns
    ident = identifiability(np.array([[2.0, 0.0], [0.0, 0.5], [0.0, 0.0]]), theta, ["a", "b"])
    assert ident["non_identifiable"] == []
    assert ident["uncertainty"]["a"] == pytest.approx(0.5)
    assert ident["uncertainty"]["b"] == pytest.approx(2.0)
    # the data see only a - b: proportional columns of opposite sign
    col = np.array([1.0, -3.0, 0.5])
    ident = identifiability(np.column_stack([col, -col]), theta, ["a", "b"])
    assert ident["non_identifiable"] == ["a", "b"]
    assert ident["condition_number"] == math.inf or ident["condition_number"] > 1e12
    assert math.isinf(ident["uncertainty"]["a"])
    # a parameter with no effect at all is flagged alone
    ident = identifiability(np.column_stack([col, np.zeros(3)]), theta, ["a", "b"])
    assert ident["non_identifiable"] == ["b"]


@pytest.fixture(scope="module")
def short_rig(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fit_rig")
    rig_recording(folder / "rig.csv", seed=5, duration=2.0, fs=2000.0)
    (folder / "spec.toml").write_text(spec_text("rig.csv"), encoding="utf-8")
    return folder


def test_mu_s_and_mu_k_together_are_flagged_but_their_difference_is_found(short_rig):
    spec = with_overrides(load_spec(short_rig / "spec.toml"),
                          {"model": {"params": {"mu_s": 0.66, "mu_k": 0.43}}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = fit(spec, parse_fit(["mu_s=0.45:0.9", "mu_k=0.2:0.44"]),
                     global_points=0).to_dict()
    assert result["fitted"] == []
    assert not result["params"]["mu_s"]["identifiable"]
    assert not result["params"]["mu_k"]["identifiable"]
    assert math.isinf(result["params"]["mu_k"]["uncertainty"])
    assert math.isinf(result["params"]["mu_s"]["uncertainty"])
    found = result["model_params"]["mu_s"] - result["model_params"]["mu_k"]
    assert found == pytest.approx(DELTA_MU, rel=0.05)


def test_fitted_spec_is_written_with_paths_relative_to_it(short_rig, tmp_path):
    spec = load_spec(short_rig / "spec.toml").with_params({"k1": 12345.0})
    path = write_fitted_spec(spec, tmp_path / "deep" / "fitted.toml")
    again = load_spec(path)
    assert again.model.params["k1"] == 12345.0
    assert [p.resolve() for p in again.recording_paths()] == [(short_rig / "rig.csv").resolve()]
    assert again.channels["disc_accel"].sign == -1
    assert not (tmp_path / "deep" / "fitted.toml").read_text().count(str(tmp_path / "deep"))


@pytest.mark.slow
def test_fit_recovers_k1_and_delta_mu_within_5_percent_from_30_percent_off(tmp_path):
    """The Done-when of issue 6: other noise seed and sensor errors than the fit assumes.

    The fit assumes white noise at the measured floor drawn with seed 0 and no offset or
    drift; the recording has seed 21, larger noise, offsets and drift on both sensors.
    """
    rig_recording(tmp_path / "rig.csv", seed=21, noise=(0.08, 0.06), offset=(0.6, -0.3),
                  drift=(0.03, 0.02))
    start = {"k1": 1.3 * STRUCTURE["k1"], "mu_s": STRUCTURE["mu_k"] + 0.7 * DELTA_MU}
    (tmp_path / "spec.toml").write_text(spec_text("rig.csv", params=start), encoding="utf-8")
    spec = load_spec(tmp_path / "spec.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = fit(spec, parse_fit(["k1=5000:20000", "delta_mu=0.05:0.5"]), workers=2,
                     progress=None).to_dict()
    params = result["params"]
    assert params["k1"]["start"] == pytest.approx(13000.0)
    assert params["delta_mu"]["start"] == pytest.approx(0.7 * DELTA_MU)
    assert params["k1"]["value"] == pytest.approx(STRUCTURE["k1"], rel=0.05)
    assert params["delta_mu"]["value"] == pytest.approx(DELTA_MU, rel=0.05)
    assert params["k1"]["identifiable"] and params["delta_mu"]["identifiable"]
    for name, truth in (("k1", STRUCTURE["k1"]), ("delta_mu", DELTA_MU)):
        p = params[name]
        assert 0 < p["uncertainty"] < 0.05 * p["value"]
        assert abs(p["value"] - truth) < 4 * p["uncertainty"]  # an interval that means it


def test_bootstrap_over_segments_gives_the_standard_error_of_the_mean_optimum():
    from groanlab.validate.profile import Slice, bootstrap_sigma

    # residual of segment k along the slice: (theta - theta_k) / 0.1, one metric; the
    # minimum of a replicate's cost is the weighted mean of its theta_k
    optima = np.array([0.96, 1.02, 1.05, 0.99, 1.01, 0.97])
    grid = np.linspace(0.8, 1.2, 81)
    r = (grid[:, None, None] - optima[None, None, :]) / 0.1
    one = Slice("x", grid, np.sum(np.mean(r, axis=2) ** 2, axis=1), r)
    k = optima.size
    expected = np.std(optima, ddof=0) / np.sqrt(k)  # bootstrap SE of a mean
    assert bootstrap_sigma(one, replicates=4000) == pytest.approx(expected, rel=0.08)


def test_an_isolated_spike_is_left_out_but_a_step_is_not():
    from groanlab.validate.profile import Slice, despiked, is_bowl

    grid = np.linspace(0.88, 1.12, 9)
    bowl = 100.0 * (grid - 1.0) ** 2
    spike = bowl.copy()
    spike[5] += 11.0  # one grid value where the detector splits a stick phase
    one = despiked(Slice("x", grid, spike, np.zeros((9, 1, 6))))
    assert one.values.size == 8 and 1.03 not in np.round(one.values, 6)
    assert is_bowl(one)
    step = bowl + np.where(grid > 1.01, 3.0, 0.0)  # a jump that stays
    kept = despiked(Slice("x", grid, step, np.zeros((9, 1, 6))))
    assert kept.values.size == 9


def test_flat_and_rough_slices_are_recognised():
    from groanlab.validate.profile import Slice, is_flat, is_rough, slice_grid

    grid = slice_grid(10.0, 5.0, 20.0)
    assert grid.size == 9 and 10.0 in grid and grid.min() >= 5.0
    empty = np.zeros((grid.size, 1, 2))
    bowl = Slice("a", grid, (grid - 10.0) ** 2, empty)
    assert not is_flat(bowl, 0.05) and is_flat(bowl, 0.7)  # half-width 1.2
    assert is_flat(Slice("a", grid, np.full(grid.size, 3.0), empty), 0.0)
    valleys = np.array([5.0, 1.0, 5.0, 9.0, 9.0, 9.0, 5.0, 1.2, 5.0])
    assert is_rough(Slice("a", grid, valleys, empty))
    assert not is_rough(Slice("a", grid, (grid - 10.0) ** 2, empty))


def test_a_jump_next_to_the_optimum_leaves_the_parameter_undetermined():
    """A metric jumping next to a slice's lowest point (a hole, not a bowl): its minimum
    is not resolved, so not identifiable (a bootstrap over segments would put every
    replicate in one grid point)."""
    from groanlab.validate.profile import (
        Slice,
        is_rough,
        slice_uncertainty,
        uncertainties,
    )

    grid = np.linspace(0.88, 1.12, 9)
    optima = np.array([0.96, 1.02, 1.05, 0.99, 1.01, 0.97])
    r = (grid[:, None, None] - optima[None, None, :]) / 0.1
    bowl = Slice("x", grid, np.sum(np.mean(r, axis=2) ** 2, axis=1), r)
    sigma, identifiable = slice_uncertainty(bowl, seen=True)
    assert identifiable and 0 < sigma < 0.05
    assert slice_uncertainty(bowl, seen=False) == (math.inf, False)
    # a metric jumping next to the lowest point so that the cost stays level there (a
    # single value's spike is left out: test_an_isolated_spike_is_left_out_but_a_step_...)
    jump = bowl.cost.copy()
    jump[int(np.argmin(jump)) + 1] = jump.min()
    rough = Slice("x", grid, jump, r)
    assert slice_uncertainty(rough, seen=True) == (math.inf, False)
    # a jump far up the bowl's wall: rough (warned about), the optimum still unique
    far = Slice("x", grid, bowl.cost + np.array([0, 9.0, 0, 0, 0, 0, 0, 0, 0]), r)
    assert is_rough(far) and slice_uncertainty(far, seen=True)[1]
    # the optimum not resolved along one parameter: the others, conditional on it, neither
    assert [ok for _, ok in uncertainties([bowl, rough], [True, True])] == [False, False]
    assert [ok for _, ok in uncertainties([bowl, far], [True, True])] == [True, True]


def test_correlated_parameters_widen_their_slice_intervals():
    """Slices hold the other parameters: for a Jacobian of two columns at 60 degrees the
    free 1-sigma is 1/sin(60 deg) times the held one; orthogonal columns keep it."""
    from groanlab.validate.profile import correlation_inflation

    assert correlation_inflation(np.eye(2)) == pytest.approx([1.0, 1.0])
    angle = np.radians(60.0)
    jac = np.array([[1.0, math.cos(angle)], [0.0, math.sin(angle)]])
    assert correlation_inflation(jac) == pytest.approx([1 / math.sin(angle)] * 2)


def test_a_combination_follows_its_fitted_reference():
    base = {"mu_s": 0.6, "mu_k": 0.4}
    assert physical_params({"delta_mu": 0.2, "mu_k": 0.3}, base, "coulomb") == pytest.approx(
        {"mu_k": 0.3, "mu_s": 0.5})


STRIBECK_IN_CONTACT = """
name = "pad-on-belt"
[params]
F = 10.0
k1 = 10000.0
V = 0.02
[[masses]]
name = "pad"
m = 0.5
role = "pad"
[[springs]]
a = "pad"
k = "k1"
[[dampers]]
a = "pad"
c = 1.0
[[contacts]]
b = "pad"
v_drive = "V"
normal_force = "F"
law = "stribeck"
mu_H = 0.6
mu_G = 0.4
[operating]
normal_force = "F"
sliding_speed = "V"
"""


def test_coefficients_written_in_a_contact_are_fittable_parameters(tmp_path):
    from groanlab.models.toml import load_model
    from groanlab.validate.calibrate import _check_names

    path = tmp_path / "belt.toml"
    path.write_text(STRIBECK_IN_CONTACT, encoding="utf-8")
    model = load_model(path)
    assert model.params["mu_H"] == 0.6 and model.params["mu_G"] == 0.4
    moved = model.with_params(mu_H=0.7)
    assert moved.contacts[0].coefficients["mu_H"] == 0.7
    assert moved.contacts[0].coefficients["mu_G"] == 0.4
    starts = _check_names(parse_fit(["delta_mu=0.05:0.5", "k1=5000:20000"]), model.params,
                          model.friction)
    assert starts == pytest.approx({"delta_mu": 0.2, "k1": 10000.0})
    # two contacts writing different values: one parameter each
    two = STRIBECK_IN_CONTACT.replace("mu_G = 0.4", "mu_G = 0.4\n" + STRIBECK_IN_CONTACT[
        STRIBECK_IN_CONTACT.index("[[contacts]]"):STRIBECK_IN_CONTACT.index("[operating]")]
        .replace("mu_H = 0.6", "mu_H = 0.65"))
    path.write_text(two, encoding="utf-8")
    params = load_model(path).params
    assert (params["mu_H_0"], params["mu_H_1"], params["mu_G"]) == (0.6, 0.65, 0.4)


@pytest.mark.slow
def test_fit_recovers_the_test_bench_stiffness_it_reports_identifiable(tmp_path):
    """One stick-slip case of the test bench's matrix (its own integrator and chain, not
    groanlab's engine): caliper-disc-2dof, Coulomb, 166 Hz, 25.6 kHz lab chain. From
    starts 50 % away (k1 x1.5, delta_mu x0.5, bounds x0.3..x3), what the fit reports
    identifiable lies within 5 % (stiffness) / 10 % (delta_mu) and within 2 sigma."""
    from groanlab.testbench.files import write_case
    from groanlab.testbench.matrix import matrix
    from groanlab.validate.spec import spec_from_dict

    case = next(c for c in matrix(16) if c.name.startswith("002_groan_rig-coulomb"))
    write_case(case, tmp_path)
    truth_file = json.loads((tmp_path / f"{case.name}.truth.json").read_text())
    mu_s, mu_k = case.coefficients["mu_s"], case.coefficients["mu_k"]
    truth = {"k1": case.params["k1"], "delta_mu": mu_s - mu_k}
    spec = spec_from_dict({
        "recording": str(tmp_path / truth_file["file"]), "channels": truth_file["channels"],
        "model": {"preset": case.topology, "friction": case.law,
                  "params": {**case.params, **case.coefficients, "k1": 1.5 * truth["k1"],
                             "mu_s": mu_k + 0.5 * truth["delta_mu"]}}}, name=case.name)
    items = [f"{n}={0.3 * v:.6g}:{3 * v:.6g}" for n, v in truth.items()]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = fit(spec, parse_fit(items), workers=1, progress=None)
    assert "k1" in result.fitted
    for name in result.fitted:
        p = result.params[name]
        error = abs(p.value - truth[name])
        assert error <= (0.10 if name == "delta_mu" else 0.05) * truth[name]
        assert error <= 2 * p.uncertainty


def test_the_fit_scores_only_the_metrics_the_verdict_scores(tmp_path):
    """A window too short for r200's pieces (0.8 s against two 0.5 s pieces of the 2 Hz
    high-pass): the verdict lists r200 as not applicable, and the fit's cost leaves it
    out too."""
    rig_recording(tmp_path / "rig.csv", seed=7, duration=0.8, fs=2000.0)
    (tmp_path / "spec.toml").write_text(spec_text("rig.csv"), encoding="utf-8")
    spec = load_spec(tmp_path / "spec.toml")
    assert "r200_difference" in chosen_metrics(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        verdict = validate_model(spec).result
        result = fit(spec, parse_fit(["k1=5000:20000"]), global_points=0).to_dict()
    assert "r200_difference" in verdict["not_applicable"]
    names = result["metrics"]["names"]
    assert "r200_difference" not in names
    assert "stick_slip_frequency_error" in names


def test_beyond_tolerance_names_the_metrics_the_optimum_does_not_reproduce():
    from groanlab.validate.calibrate import MISSING_RESIDUAL, beyond_tolerance

    names = ("a", "b", "c", "d")
    assert beyond_tolerance(names, (0.3, -0.99, 1.0, 0.0)) == {}
    # beyond on either side; a metric the model cannot give is the caller's to report
    assert beyond_tolerance(names, (1.2, -2.5, MISSING_RESIDUAL, 0.1)) == {"a": 1.2,
                                                                         "b": -2.5}


def test_an_optimum_beyond_a_tolerance_fits_nothing(short_rig):
    """A tolerance no model can meet on this recording (the pad's RMS ratio to 1e-5):
    the optimum's profile is still a bowl, but the model there does not reproduce the
    recording, so nothing is reported as fitted and the warning names the metric."""
    spec = with_overrides(load_spec(short_rig / "spec.toml"),
                          {"metrics": {"rms_ratio_pad_accel": 1e-5}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = fit(spec, parse_fit(["k1=5000:20000"]), global_points=0).to_dict()
    residual = dict(zip(result["metrics"]["names"], result["metrics"]["residuals"],
                        strict=True))["rms_ratio_pad_accel"]
    assert abs(residual) > 1
    assert result["fitted"] == []
    assert not result["params"]["k1"]["identifiable"]
    assert any("does not reproduce" in w and "rms_ratio_pad_accel" in w
               for w in result["warnings"])
