"""Running the model alongside: conditions, their precedence, and the placed simulation."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.engine import simulate
from groanlab.errors import ChannelError
from groanlab.models.presets import preset
from groanlab.recording import Recording, Signal
from groanlab.validate.alongside import build_model, operating_conditions, simulate_alongside
from groanlab.validate.spec import ModelSpec


def rec_with(pressure=None, wheel=None, meta=None):
    sigs = [Signal("a", np.zeros(10), "m/s^2", fs=100.0, meta={"role": "pad_accel"})]
    if pressure is not None:
        sigs.append(Signal("p", np.full(10, pressure), "Pa", fs=100.0,
                           meta={"role": "brake_pressure"}))
    if wheel is not None:
        sigs.append(Signal("w", np.full(10, wheel), "rad/s", fs=100.0,
                           meta={"role": "wheel_speed"}))
    return Recording(sigs, meta or {})


def test_conditions_from_recorded_channels_spec_and_metadata():
    rec = rec_with(pressure=2e5, wheel=-0.5, meta={"conditions": {"normal_force": 7.0}})
    out = operating_conditions(rec, {"piston_area": 5e-5, "friction_radius": 0.12})
    assert out["normal_force"] == pytest.approx(10.0)
    assert out["sliding_speed"] == pytest.approx(0.06)  # |mean wheel speed| x radius
    given = operating_conditions(rec, {"normal_force": 3.0, "piston_area": 5e-5})
    assert given["normal_force"] == 3.0 and given["sources"]["normal_force"] == "spec"
    meta = operating_conditions(rec, {})
    assert meta["normal_force"] == 7.0 and meta["sliding_speed"] is None
    with pytest.raises(ChannelError, match="brake_pressure"):
        operating_conditions(rec_with(), {"piston_area": 1e-4})


def test_explicit_parameters_win_over_conditions():
    spec = ModelSpec(preset="caliper-disc-2dof", params={"k1": 2e4})
    model = build_model(spec, {"normal_force": 12.0, "sliding_speed": 0.004})
    assert model.params["F"] == 12.0 and model.params["k1"] == 2e4
    assert model.conditions()["sliding_speed"] == pytest.approx(0.004)
    pinned = build_model(ModelSpec(preset="caliper-disc-2dof", params={"F": 9.0}),
                         {"normal_force": 12.0})
    assert pinned.params["F"] == 9.0


def test_simulation_is_placed_on_the_window_after_the_transient():
    model = preset("caliper-disc-2dof", m1=0.5, m2=0.5, v_belt=0.02)
    fs, n, skip_s = 2000.0, 3001, 0.5
    placed = simulate_alongside(model, fs=fs, n=n, t0=10.0, transient_s=skip_s)
    assert placed.names == ["pad_accel", "disc_accel"]
    pad = placed["pad_accel"]
    assert (pad.n, pad.fs, pad.t0) == (n, fs, 10.0)
    reference = simulate(model, duration=skip_s + (n - 1) / fs, fs=fs)["pad_accel"].values
    # the window is integrated afresh from the transient's end state: the same
    # trajectory to the integrator's tolerance, not bit for bit
    window = reference[int(skip_s * fs):]
    np.testing.assert_allclose(pad.values, window, rtol=0, atol=1e-6 * np.abs(window).max())
    assert placed.meta["synthetic"] and placed.meta["model"] == "caliper-disc-2dof"
