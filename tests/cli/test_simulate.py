"""``groanlab simulate`` and ``groanlab models`` end to end (in process)."""

from __future__ import annotations

import json

import pytest

import groanlab as gl
from groanlab.cli import main
from groanlab.models.presets import PRESETS

# preset: (transient s, stick-slip Hz, stick fraction) of the default-duration runs, as
# pinned (and checked against scipy) in tests/engine/test_presets_regression.py
PINNED_CLI = {
    "minimal-1dof": (2.0, 2.1113526733913, 0.8400984931244753),
    "caliper-disc-2dof": (10.0, 0.8011788157274525, 0.9314328278533034),
    "wheel-2dof": (10.0, 0.4829309281234383, 0.8741283273066075),
    "caliper-wheel-3dof": (10.0, 1.5908739423404572, 0.8757825856053433),
}


def _json(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_runs_with_its_defaults(capsys, name):
    d = _json(capsys, ["simulate", name, "--json", "--fs", "500"])
    assert d["model"] == name and d["params"] == gl.preset(name).params
    for key in ("stick_slip_frequency_hz", "stick_fraction", "groan"):
        assert d[key] is not None and d[key] > 0
    has_pad = any(s.role == "pad_accel" for s in gl.preset(name).sensors.values())
    for key in ("groan_frequency_hz", "level_rms_m_s2"):  # from the pad accelerometer
        assert (d[key] is not None and d[key] > 0) if has_pad else d[key] is None
    duration, _ = PRESETS[name].run
    assert d["duration_s"] == duration and d["transient_s"] == duration / 4


@pytest.mark.parametrize("name", list(PINNED_CLI))
def test_default_runs_give_the_pinned_features(capsys, name):
    transient, freq, fraction = PINNED_CLI[name]
    d = _json(capsys, ["simulate", name, "--json", "--fs", "100", "--transient", str(transient)])
    assert d["stick_slip_frequency_hz"] == pytest.approx(freq, rel=1e-6)
    assert d["stick_fraction"] == pytest.approx(fraction, rel=1e-6)


def test_set_friction_and_output(capsys, tmp_path):
    out = tmp_path / "sim.csv"
    d = _json(capsys, ["simulate", "seemann-hetzler-2dof", "--set", "N=2500", "d1=30",
                       "--friction", "stribeck", "--duration", "0.3", "--fs", "5000",
                       "-o", str(out), "--json"])
    assert d["params"]["N"] == 2500 and d["params"]["d1"] == 30 and d["friction"] == "stribeck"
    rec = gl.read(out)
    assert rec.by_role("pad_accel").n == 1501 and rec.by_role("stick").values.max() == 1.0


def test_toml_model_from_the_command_line(capsys, tmp_path):
    path = gl.save_model(gl.preset("minimal-1dof"), tmp_path / "m.toml")
    d = _json(capsys, ["simulate", str(path), "--set", "F=12", "--json", "--fs", "200"])
    assert d["params"]["F"] == 12 and d["conditions"]["normal_force"] == 12
    assert d["duration_s"] == 2.0


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "caliper-disc-2dof", "--set", "m1=-1"], "m1"),
    (["simulate", "minimal-1dof", "--set", "mu_k=0.9"], "mu_k"),
    (["simulate", "minimal-1dof", "--set", "zeta=1"], "zeta"),
    (["simulate", "minimal-1dof", "--friction", "lugre"], "lugre"),
    (["simulate", "no-such-preset"], "unknown preset"),
    (["simulate", "/nonexistent/m.toml"], "no such file"),
    (["simulate", "minimal-1dof", "--duration", "-2"], "duration"),
])
def test_bad_input_exits_2_naming_the_culprit(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and needle in err and len(err.strip().splitlines()) == 1


def test_models_lists_every_preset_from_the_registry(capsys):
    d = _json(capsys, ["models", "--json"])
    assert [p["name"] for p in d["presets"]] == list(PRESETS)
    assert [law["name"] for law in d["laws"]] == list(gl.LAWS)
    wei = next(p for p in d["presets"] if p["name"] == "wei-4dof")
    assert wei["friction"] == "tanh-exp" and wei["operating"]["normal_force"] == "F_N"
    f_n = next(q for q in wei["params"] if q["name"] == "F_N")
    assert f_n == {"name": "F_N", "default": 1000.0, "unit": "N", "chosen": False,
                   "doc": "brake (normal) force, the bifurcation parameter"}
    assert main(["models", "seemann-hetzler-2dof"]) == 0
    text = capsys.readouterr().out
    assert "eq. 13" in text and "(chosen)" in text
