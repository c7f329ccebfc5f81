"""groanlab.analysis.analyze: channels, features, bad input, the routes without a pad."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

sys.path.insert(0, str(Path(__file__).parent / "signal"))
from rig_generator import rig_recording

from groanlab._util.jsonable import to_jsonable
from groanlab.analysis import OPTIONS, Analysis, analyze
from groanlab.analysis.methods import StickMethod
from groanlab.errors import GroanlabError, ParameterError
from groanlab.recording import Recording, Signal
from groanlab.signal.spectral import welch_psd

KEYS = ("stick_slip_frequency_hz", "stick_fraction", "n_stick_phases", "mean_stick_s",
        "mean_slip_s", "groan", "groan_confidence", "groan_band_hz", "groan_frequency_hz",
        "burst_rate_hz", "level_rms_m_s2", "level_rms_g", "stick_fraction_reason", "r200",
        "spectral_centroid_hz", "episodes", "channels", "settings", "warnings")


def _rec(truth, *, pad=None, disc=None, unit="m/s^2", **meta) -> Recording:
    pad = truth.pad if pad is None else pad
    disc = truth.disc if disc is None else disc
    sigs = [Signal("a_pad", pad, unit=unit, fs=truth.fs, meta={"role": "pad_accel"}),
            Signal("a_disc", disc, unit=unit, fs=truth.fs, meta={"role": "disc_accel"})]
    return Recording(sigs, {"source": "generated", **meta})


@pytest.fixture(scope="module")
def truth():
    return rig_recording()


def _rate(breaks):
    return (breaks.size - 1) / (breaks[-1] - breaks[0])


def test_features_of_a_rig_recording(truth):
    result = analyze(_rec(truth))
    assert isinstance(result, Analysis)
    data = result.to_dict()
    assert set(KEYS) <= set(data)
    json.dumps(to_jsonable(data), allow_nan=False)
    assert data["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)
    assert data["stick_slip_frequency_hz"] == pytest.approx(_rate(truth.breakaways), rel=0.01)
    assert data["groan"] is True and data["groan_confidence"] > 0.9
    assert data["stick_fraction_reason"] is None and data["burst_rate_hz"] is None
    # the groan frequency is the peak of the exact pad acceleration's spectrum
    f, S = welch_psd(truth.rel_acc, truth.fs)
    band = (f >= 10) & (f <= 1000)
    f_true = f[band][np.argmax(S[band])]
    assert abs(data["groan_frequency_hz"] - f_true) <= f[1] - f[0]
    assert data["level_rms_g"] == pytest.approx(data["level_rms_m_s2"] / 9.80665)
    assert 0.99 < data["r200"] <= 1.0  # a 15 Hz groan: almost all power below 200 Hz
    assert data["channels"] == {"pad_accel": "a_pad", "disc_accel": "a_disc"}
    assert data["settings"]["stick_method"] == "pad-disc relative acceleration"
    assert len(data["episodes"]) == 1 and data["warnings"] == []
    assert np.max(np.abs(result.breakaways - truth.breakaways)) <= 1e-3
    assert result.stick_signal.values.mean() == pytest.approx(data["stick_fraction"])
    assert result.rel_vel.unit == "m/s" and result.rel_vel.role == "rel_vel"


def test_window_and_velocity_channels(truth):
    result = analyze(_rec(truth), t_from=1.0, t_to=3.0)
    inside = truth.breakaways[(truth.breakaways > 1.0) & (truth.breakaways < 3.0)]
    assert result.breakaways.size == inside.size
    assert np.max(np.abs(result.breakaways - inside)) <= 1e-3
    vel = analyze(_rec(truth, pad=np.cumsum(truth.pad) / truth.fs,
                       disc=np.cumsum(truth.disc) / truth.fs, unit="m/s"))
    assert vel.channels == {"pad_vel": "a_pad", "disc_vel": "a_disc"}
    assert vel["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)


def test_without_a_disc_channel_the_disc_moves_at_constant_speed():
    truth = rig_recording(common=0.0, seed=4)
    rec = Recording([Signal("pad", truth.pad, unit="m/s^2", fs=truth.fs,
                            meta={"role": "pad_accel"})])
    with pytest.warns(UserWarning, match="no disc channel"):
        result = analyze(rec)
    assert result["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)
    assert any("no disc" in w for w in result.warnings)


def test_options_are_checked(truth):
    rec = _rec(truth)
    with pytest.raises(ParameterError, match="unknown option"):
        analyze(rec, exit_sigmas=4)
    with pytest.raises(ParameterError, match="min_cycles"):
        analyze(rec, min_cycles=2.5)
    with pytest.raises(ParameterError, match="highpass"):
        analyze(rec, highpass_hz=0.0)
    assert analyze(rec, exit_sigma=6.0).settings["exit_sigma"] == 6.0
    assert set(OPTIONS) <= set(analyze(rec).settings)


def test_bad_channels_give_errors(truth):
    n = truth.pad.size
    with pytest.raises(GroanlabError, match="constant"):
        analyze(_rec(truth, pad=np.full(n, 0.3)))
    with pytest.raises(GroanlabError, match="too few"):
        analyze(_rec(truth, pad=np.full(n, np.nan)))
    with pytest.raises(GroanlabError, match="too few"):
        analyze(_rec(truth), t_from=1.0, t_to=1.004)
    with pytest.raises(GroanlabError, match="no channel 'nope'"):
        analyze(_rec(truth), pad="nope")
    volts = Recording([Signal("v", truth.pad, unit="V", fs=truth.fs)])
    with pytest.raises(GroanlabError, match="neither m/s"):
        analyze(volts, pad="v")


def test_damaged_channels_give_warnings(truth):
    pad = truth.pad.copy()
    pad[1000:1050] = np.nan
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        holed = analyze(_rec(truth, pad=pad))
    assert any("NaN" in w for w in holed.warnings)
    assert holed["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)
    clipped = np.clip(truth.pad, -15.0, 15.0)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        result = analyze(_rec(truth, pad=clipped))
    assert any("clipped" in w for w in result.warnings)


def test_simulated_channels_without_a_pad():
    fs = 1000.0
    t = np.arange(4000) / fs
    v = np.clip(np.sin(2 * np.pi * 5 * t + 0.01), 0, None)
    rec = Recording([Signal("rel_vel", v, unit="m/s", fs=fs, meta={"role": "rel_vel"}),
                     Signal("stick", (v == 0).astype(float), unit="1", fs=fs,
                            meta={"role": "stick"})], {"synthetic": True})
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        result = analyze(rec)
    assert result.settings["stick_method"] is StickMethod.STICK_CHANNEL
    assert json.loads(json.dumps(result.to_dict()))["settings"]["stick_method"] == "stick channel"
    assert result["stick_fraction"] == pytest.approx(0.5, abs=0.01)
    assert result["stick_slip_frequency_hz"] == pytest.approx(5.0, rel=0.01)
    assert any("no pad channel" in w for w in result.warnings)
    only_v = Recording([rec["rel_vel"]])
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert analyze(only_v).settings["stick_method"] is StickMethod.REL_VEL


def test_friction_force_route_on_measured_data():
    path = Path("/work/shared/datasets/colas2019-stickslip/k1002Nm_v42.mat")
    if not path.exists():
        pytest.skip(f"{path} not available")
    import groanlab

    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        rec = groanlab.read(path)
        result = analyze(rec, force="Fnorm")
    assert result.settings["stick_method"] == "friction-force drops"
    assert 500 <= result["n_force_events"] <= 620
    # the median breakaway rate of this irregular stick-slip lies within 5 % of the mean
    assert result["stick_slip_frequency_hz"] == pytest.approx(1 / result["mean_force_period_s"],
                                                              rel=0.05)
    assert result["groan"] and result["stick_fraction"] > 0.9  # slow loading, quick drops
    assert result.channels == {"friction_force": "Fnorm"}


@pytest.mark.slow
def test_minutes_of_intermittent_groan():
    """170 s at 10 kHz: three groan episodes separated by 20 s and 30 s holds."""
    truth = rig_recording(duration=120.0, holds=[(300, 20.0), (900, 30.0)])
    result = analyze(_rec(truth))
    assert result["stick_fraction"] == pytest.approx(truth.stick.mean(), abs=0.02)
    assert result.breakaways.size == truth.breakaways.size
    assert np.max(np.abs(result.breakaways - truth.breakaways)) <= 1e-3
    assert [e.n_cycles for e in result.episodes] == [300, 600, 891]
    for ep, group in zip(result.episodes, np.split(truth.breakaways, [300, 900])):
        assert ep.stick_slip_frequency_hz == pytest.approx(_rate(group), rel=0.01)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pad=hnp.arrays(np.float64, st.integers(1, 3000),
                      elements=st.floats(-1e4, 1e4) | st.just(float("nan"))),
       fs=st.sampled_from([100.0, 2000.0, 10_000.0]))
def test_analyze_returns_bounded_numbers_or_a_clear_error(pad, fs):
    rec = Recording([Signal("pad", pad, unit="m/s^2", fs=fs, meta={"role": "pad_accel"})])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = analyze(rec)
        except GroanlabError:
            return
    fraction = result["stick_fraction"]
    assert (fraction is None) == (not result["groan"])
    assert fraction is None or 0.0 <= fraction <= 1.0
    assert (result["stick_slip_frequency_hz"] or 0.0) >= 0
    assert 0.0 <= result["groan_confidence"] <= 1.0
    json.dumps(to_jsonable(result.to_dict()), allow_nan=False)


def test_a_missed_breakaway_does_not_slow_the_breakaway_rate():
    """Bursty groan: intervals shorten through each burst (here from 3.75 ms to 3.21 ms,
    as on the test bench). Dropping breakaways joins two intervals into one; the
    median rate must stay that of the full sequence (the truth), not one interval off."""
    from groanlab.analysis.groan import cycle_intervals, stick_slip_rate
    from groanlab.signal.slipevents import Episode

    intervals = np.linspace(3.75e-3, 3.21e-3, 10)
    full = np.concatenate(([0.0], np.cumsum(intervals)))
    truth = float(np.median(1.0 / intervals))
    missed = np.delete(full, [3, 7])  # two breakaways the detector did not see
    episode = Episode(start_s=0.0, end_s=float(full[-1]), n_cycles=missed.size,
                      stick_slip_frequency_hz=0.0, stick_fraction=0.5, rms=1.0)
    assert stick_slip_rate([episode], missed, 0.0) == pytest.approx(truth, rel=2e-3)
    assert np.median(1.0 / np.diff(missed)) < 0.98 * truth  # what the plain median gives
    assert cycle_intervals(np.diff(missed)).size == intervals.size
    # a regular sequence without a miss is left alone
    assert np.array_equal(cycle_intervals(intervals), intervals)
