"""Running the model alongside: conditions, their precedence, and the placed simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfreqz

from groanlab.engine import simulate
from groanlab.errors import ChannelError
from groanlab.models.presets import preset
from groanlab.recording import Recording, Signal
from groanlab.validate.alongside import (
    OVERSAMPLING,
    build_model,
    converter_samples,
    operating_conditions,
    simulate_alongside,
)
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
    fine = simulate(model, duration=skip_s + (n - 1) / fs, fs=OVERSAMPLING * fs)
    reference = converter_samples(fine["pad_accel"].values, OVERSAMPLING * fs, OVERSAMPLING)
    # the window is integrated afresh from the transient's end state: the same
    # trajectory to the integrator's tolerance, not bit for bit; the converter filter's
    # start differs (the reference runs on through the transient), the rest does not
    window = reference[int(skip_s * fs):]
    inside = slice(100, -100)
    np.testing.assert_allclose(pad.values[inside], window[inside], rtol=0,
                               atol=1e-5 * np.abs(window).max())
    assert placed.meta["synthetic"] and placed.meta["model"] == "caliper-disc-2dof"


def test_the_converter_keeps_the_band_and_takes_out_what_would_alias():
    fs_fine, factor = 20_000.0, OVERSAMPLING
    fs = fs_fine / factor
    t = np.arange(40_000) / fs_fine
    kept = np.sin(2 * np.pi * 0.2 * fs * t)        # 2 kHz: in the band
    aliasing = np.sin(2 * np.pi * 0.8 * fs * t)    # 8 kHz: would fold onto 2 kHz
    out = converter_samples(kept + aliasing, fs_fine, factor)
    middle = slice(500, -500)
    assert out.size == t.size // factor
    # causal, as an anti-alias filter before the converter: the 2 kHz tone comes out
    # with the 8th-order Butterworth's gain and phase at 2 kHz (cutoff 0.4 fs)
    _, h = sosfreqz(butter(8, 0.4 * fs, fs=fs_fine, output="sos"), [0.2 * fs], fs=fs_fine)
    expected = np.abs(h[0]) * np.sin(2 * np.pi * 0.2 * fs * t + np.angle(h[0]))
    assert np.abs(h[0]) == pytest.approx(1.0, abs=1e-4)
    np.testing.assert_allclose(out[middle], expected[::factor][middle], atol=1e-3)
    # read without the low-pass, the 8 kHz tone lands on the 2 kHz one
    folded = (kept + aliasing)[::factor]
    assert np.abs(folded[middle] - kept[::factor][middle]).max() > 0.5
