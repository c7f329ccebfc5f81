"""The stability, bifurcation, lyapunov and study verbs: JSON shapes, plots, bad input."""

from __future__ import annotations

import json

import pytest

from groanlab.cli import main


def run_json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_stability_json_has_the_contract_keys(capsys):
    data = run_json(capsys, ["stability", "wei-4dof", "--rho", "0.05"])
    assert data["verdict"] == "marginally stable" and data["stable"] is False
    assert all(len(lam) == 2 for lam in data["eigenvalues"])  # complex as [re, im]
    assert len(data["natural_frequencies_hz"]) == len(data["damping_ratios"])
    assert data["hurwitz"]["zero_roots"] == 1
    assert {c["name"] for c in data["hurwitz"]["conditions"]} >= {"a0", "H1"}
    assert len(data["stuck"]["eigenvalues"]) == 6


def test_stability_map_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "map.png"
    data = run_json(capsys, ["stability", "seemann-hetzler-2dof", "--map", "d1=0:100:6",
                             "rho=-0.05:0.05:11", "-o", str(plot)])
    assert data["agree"] and len(data["stable"]) == 6 and len(data["stable"][0]) == 11
    assert data["border"] and plot.stat().st_size > 1000


def test_bifurcation_json_shape(capsys):
    data = run_json(capsys, ["bifurcation", "minimal-1dof", "--sweep", "F=9:11:2",
                             "--transient", "6", "--duration", "4", "--workers", "1"])
    assert data["param"] == "F" and [p["value"] for p in data["points"]] == [9.0, 11.0]
    assert all(p["period"] == 1 and p["aperiodic"] is False for p in data["points"])


def test_bifurcation_and_lyapunov_take_a_toml_model(capsys, tmp_path):
    from groanlab.models import preset
    from groanlab.models.toml import save_model

    path = save_model(preset("minimal-1dof"), tmp_path / "belt.toml")
    data = run_json(capsys, ["bifurcation", str(path), "--sweep", "F=9:11:2",
                             "--transient", "6", "--duration", "4", "--workers", "1"])
    assert [p["period"] for p in data["points"]] == [1, 1]
    data = run_json(capsys, ["lyapunov", str(path), "--friction", "linear", "--set",
                             "v_eps=1e-3", "V=0.01", "--duration", "2", "--transient", "1"])
    assert len(data["exponents"]) == len(data["uncertainties"]) == 2


def test_lyapunov_json_and_study_table(capsys):
    data = run_json(capsys, ["lyapunov", "minimal-1dof", "--friction", "linear", "--set",
                             "v_eps=1e-3", "V=0.01", "--duration", "2", "--transient", "1"])
    assert len(data["exponents"]) == len(data["uncertainties"]) == 2
    assert data["stopped_by"] == "duration"
    assert data["verdict"] in ("chaotic", "regular", "undecided")
    assert data["sum"] == pytest.approx(data["jacobian_trace_mean"], rel=1e-4)
    assert main(["study", "minimal-1dof", "--sweep", "V=0.001:0.002:2", "--duration", "6",
                 "--transient", "3", "--workers", "1"]) == 0
    assert "V" in capsys.readouterr().out


def test_study_table_says_failed_not_no_stick_slip_when_a_run_fails(capsys):
    # 1e12 s at the default rate cannot be held in memory: each run fails at once
    assert main(["study", "minimal-1dof", "--sweep", "F=5:6:2", "--duration", "1e12",
                 "--transient", "1", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert out.count("(failed: duration = 1e+12 s") == 2 and "no stick-slip" not in out


@pytest.mark.parametrize("argv, message", [
    (["stability", "nope"], "unknown preset"),
    (["stability", "minimal-1dof", "-o", "x.png"], "--map"),
    (["bifurcation", "minimal-1dof", "--sweep", "F=1:2"], "range"),
    (["bifurcation", "minimal-1dof", "--sweep", "zz=1:2:2"], "no parameter"),
    (["lyapunov", "minimal-1dof", "--duration", "-1", "--friction", "linear"], "duration"),
])
def test_bad_input_is_a_one_line_error(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and message in err and len(err.strip().splitlines()) == 1
