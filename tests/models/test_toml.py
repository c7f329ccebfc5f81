"""TOML models: matrix-form round trip, element form, errors."""

from __future__ import annotations

import numpy as np
import pytest

import groanlab as gl
from groanlab.errors import GroanlabError, ParameterError
from groanlab.models.presets import PRESETS

ELEMENTS = """
name = "belt"
[params]
F = 10.0
k = 10000.0
V = 0.001
[[masses]]
name = "pad"
m = 5.0
role = "pad"
[[springs]]
a = "pad"
k = "k"
[[dampers]]
a = "pad"
c = 1.0
[[contacts]]
b = "pad"
v_drive = "V"
normal_force = "F"
law = "coulomb"
mu_s = 0.6
mu_k = 0.4
[operating]
normal_force = "F"
sliding_speed = "V"
"""


@pytest.mark.parametrize("name", list(PRESETS))
def test_matrix_form_round_trip(tmp_path, name):
    m = gl.preset(name)
    path = gl.save_model(m, tmp_path / f"{name}.toml")
    back = gl.load_model(path)
    for key in ("M", "C", "K", "f_ext"):
        assert np.array_equal(getattr(back, key), getattr(m, key))
    assert back.dof_names == m.dof_names and dict(back.params) == dict(m.params)
    assert dict(back.operating) == dict(m.operating) and back.friction == m.friction
    for a, b in zip(back.contacts, m.contacts):
        assert np.array_equal(a.w, b.w) and np.array_equal(a.B, b.B)
        assert (a.v_drive, a.normal_force, a.law) == (b.v_drive, b.normal_force, b.law)
        assert dict(a.coefficients) == dict(b.coefficients)
    for key, s in m.sensors.items():
        t = back.sensors[key]
        assert (t.role, t.unit, t.offset) == (s.role, s.unit, s.offset)
        assert all(np.array_equal(getattr(t, f), getattr(s, f)) for f in ("q", "v", "a", "force"))
    assert back.with_params(**{m.operating["normal_force"]: 5.0}).conditions()["normal_force"] == 5


def test_element_form_equals_the_preset(tmp_path):
    (tmp_path / "belt.toml").write_text(ELEMENTS)
    m = gl.load_model(tmp_path / "belt.toml")
    p = gl.preset("minimal-1dof")
    for key in ("M", "C", "K", "f_ext"):
        assert np.array_equal(getattr(m, key), getattr(p, key))
    assert m.contacts[0].w.tolist() == [-1.0] and m.contacts[0].B.tolist() == [1.0]
    assert m.conditions() == p.conditions()
    a = gl.simulate(m, duration=1.0, fs=500.0)
    b = gl.simulate(p, duration=1.0, fs=500.0)
    assert np.array_equal(a["rel_vel"].values, b["rel_vel"].values)
    assert m.with_params(F=20.0).contacts[0].normal_force == 20.0
    with pytest.raises(ParameterError, match="unknown parameter 'G'"):
        m.with_params(G=1.0)


def test_element_form_frames_and_errors(tmp_path):
    doc = ELEMENTS.replace('name = "pad"\nm = 5.0', 'name = "pad"\nm = 5.0\nframe_velocity = 0.5')
    (tmp_path / "f.toml").write_text(doc)
    m = gl.load_model(tmp_path / "f.toml")
    assert m.contacts[0].v_drive == pytest.approx(0.001 - 0.5)  # belt minus the pad's frame
    (tmp_path / "bad.toml").write_text(ELEMENTS.replace("m = 5.0", "m = -5.0"))
    with pytest.raises(ParameterError, match="mass 'pad'"):
        gl.load_model(tmp_path / "bad.toml")
    (tmp_path / "typo.toml").write_text(ELEMENTS.replace('k = "k"', 'k = "kk"'))
    with pytest.raises(ParameterError, match="'kk'"):
        gl.load_model(tmp_path / "typo.toml")
    (tmp_path / "nomass.toml").write_text(ELEMENTS.replace("m = 5.0", "mass = 5.0"))
    with pytest.raises(ParameterError, match=r"mass 'pad': m: missing \(a number"):
        gl.load_model(tmp_path / "nomass.toml")
    (tmp_path / "junk.toml").write_text("name = [")
    with pytest.raises(GroanlabError, match="not a valid TOML"):
        gl.load_model(tmp_path / "junk.toml")
    with pytest.raises(GroanlabError, match="no such file"):
        gl.load_model(tmp_path / "missing.toml")
