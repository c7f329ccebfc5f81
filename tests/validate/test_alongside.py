"""Running the model alongside: conditions, their precedence, and the placed simulation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, residue, sosfreqz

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
    kept = np.sin(2 * np.pi * 0.2 * fs * t)        # 500 Hz: in the band
    aliasing = np.sin(2 * np.pi * 1.8 * fs * t)    # 4.5 kHz: would fold onto 500 Hz
    out = converter_samples(kept + aliasing, fs_fine, factor)
    middle = slice(500, -500)
    assert out.size == t.size // factor
    # causal, as an anti-alias filter before the converter: the 2 kHz tone comes out
    # with the 8th-order Butterworth's gain and phase at 500 Hz (cutoff 0.4 fs)
    _, h = sosfreqz(butter(8, 0.4 * fs, fs=fs_fine, output="sos"), [0.2 * fs], fs=fs_fine)
    expected = np.abs(h[0]) * np.sin(2 * np.pi * 0.2 * fs * t + np.angle(h[0]))
    assert np.abs(h[0]) == pytest.approx(1.0, abs=1e-4)
    np.testing.assert_allclose(out[middle], expected[::factor][middle], atol=1e-3)
    # read without the low-pass, the 4.5 kHz tone lands on the 500 Hz one
    folded = (kept + aliasing)[::factor]
    assert np.abs(folded[middle] - kept[::factor][middle]).max() > 0.5


def _analogue_step_response(t: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """Step response of the analogue 8th-order Butterworth at ``cutoff_hz`` (0 for t < 0).

    By partial fractions of H(s) / s with the cutoff normalised to 1 rad/s:
    ``sum_i r_i / p_i (exp(p_i w t) - 1)`` over the poles ``p_i`` and residues ``r_i``.
    """
    r, p, _ = residue(*butter(8, 1.0, analog=True))
    wt = 2 * np.pi * cutoff_hz * np.clip(t, 0.0, None)
    out = np.real(np.sum(r / p * (np.exp(np.outer(wt, p)) - 1.0), axis=1))
    return np.where(t > 0, out, 0.0)


def test_the_converter_view_sees_friction_jumps_as_an_analogue_anti_alias_filter():
    # a friction jump is a step at any instant between samples; an analogue anti-alias
    # filter ahead of the sampler turns it into its step response, read at the sample
    # times. The converter view (run at OVERSAMPLING x the rate, the jump on the next
    # fine sample) must give that response to a small part of the jump.
    fs = 10_000.0
    cutoff = 0.4 * fs
    rng = np.random.default_rng(3)
    t_fine = np.arange(round(0.02 * OVERSAMPLING * fs)) / (OVERSAMPLING * fs)
    worst = 0.0
    for t_jump in 0.005 + rng.uniform(0.0, 1.0 / fs, size=8):
        fine = (t_fine >= t_jump).astype(float)
        out = converter_samples(fine, OVERSAMPLING * fs, OVERSAMPLING)
        truth = _analogue_step_response(t_fine[::OVERSAMPLING] - t_jump, cutoff)
        worst = max(worst, float(np.abs(out - truth).max()))
    # a jump lands up to 1 / (OVERSAMPLING fs) late on the fine grid; times the step
    # response's steepest slope (2.12 x cutoff per second for the 8th-order
    # Butterworth) that bounds the error
    assert worst < 2.2 * cutoff / (OVERSAMPLING * fs)
    # a view at twice the rate misses it by four times as much: it moves the edges
    coarse_t = np.arange(round(0.02 * 2 * fs)) / (2 * fs)
    coarse = converter_samples((coarse_t >= 0.005 + 0.49 / fs).astype(float), 2 * fs, 2)
    truth = _analogue_step_response(coarse_t[::2] - (0.005 + 0.49 / fs), cutoff)
    assert np.abs(coarse - truth).max() > 2 * worst
