"""Stick phases against exactly known ones (analytic rig generator, no shared code).

The generated recordings (tests/signal/rig_generator.py) have noise RMS 5 % of the
relative-acceleration RMS on each sensor (7 % on the difference), offsets of 0.7 and
-0.3 m/s^2, a slow drift (0.05 Hz sine and a ramp, 0.2 m/s^2), a common vibration of
both sensors, and 16-bit quantisation over +-50 m/s^2, at 10 kHz.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from rig_generator import rig_recording
from sensor_chain import stick_slip

from groanlab.errors import GroanlabError
from groanlab.signal.slipevents import groan_episodes
from groanlab.signal.stickslip import stick_from_mask, stick_from_rel_vel, stick_phases

CASES = {
    "periodic": {},
    "random static friction": {"mu_s": (0.56, 0.64), "seed": 3},
    "wide static friction": {"mu_s": (0.52, 0.7), "seed": 7},
    "slow drive": {"v_b": 0.03, "seed": 11, "mu_s": (0.58, 0.62)},
    "long sticks, 2.5 Hz": {"v_b": 0.005, "duration": 12.0, "seed": 13},
    "130 Hz groan at 50 kHz": {"k": 4e6, "v_b": 0.02, "fs": 50_000.0, "duration": 1.0,
                               "full_scale": 2000.0, "seed": 17},
}


def _true_rate(breaks: np.ndarray) -> float:
    return (breaks.size - 1) / (breaks[-1] - breaks[0])


@pytest.mark.parametrize("case", CASES)
def test_stick_phases_match_the_exact_ones(case):
    truth = rig_recording(**CASES[case])
    assert truth.noise_rms >= 0.05 * np.sqrt(np.mean(truth.rel_acc**2))
    assert np.abs(truth.pad).max() < truth.full_scale  # quantised, not clipped
    found = stick_phases(truth.pad, truth.disc, truth.fs)
    assert abs(found.stick_fraction - truth.stick.mean()) <= 0.02
    assert found.stick_slip_frequency_hz == pytest.approx(_true_rate(truth.breakaways),
                                                          rel=0.01)
    assert found.breakaways.size == truth.breakaways.size
    assert np.max(np.abs(found.breakaways - truth.breakaways)) <= 1e-3
    starts = found.intervals[1:, 0]  # the first phase starts with the recording
    assert np.max(np.abs(starts - truth.stick_starts[:starts.size])) <= 1e-3
    assert 0.5 < found.confidence <= 1.0


def test_rolling_median_ignores_pulses_and_follows_drift():
    from groanlab.signal.intervals import rolling_median

    n = 100_000
    x = np.full(n, 0.7) + 1e-5 * np.arange(n)  # offset and drift
    pulses = np.zeros(n)
    for start in range(500, n, 2000):
        pulses[start:start + 600] = 20 * np.sin(np.linspace(0, 3 * np.pi, 600))
    base = rolling_median(x + pulses, 10_000)
    assert np.max(np.abs(base - x)) < 0.05  # 30 % of the time in pulses of +-20


def test_noise_free_recordings_work_too():
    truth = rig_recording(noise_ratio=0.0, pad_offset=0.0, disc_offset=0.0, drift=0.0,
                          common=0.0)
    found = stick_phases(truth.pad, truth.disc, truth.fs)
    assert abs(found.stick_fraction - truth.stick.mean()) <= 0.005
    assert np.max(np.abs(found.breakaways - truth.breakaways)) <= 2e-4
    assert found.confidence > 0.9


@pytest.mark.slow
@pytest.mark.parametrize("name", ["caliper-disc-2dof", "minimal-1dof", "seemann-hetzler-2dof"])
def test_simulated_switch_model_agrees(name):
    """One code path: the detector on a simulated preset against its own stick state.

    (Presets whose friction law has a true stick; the tanh-smoothed law of wei-4dof has
    none: its relative acceleration stays large where |rel_vel| is small.)
    """
    presets = pytest.importorskip("groanlab.models.presets")
    engine = pytest.importorskip("groanlab.engine.simulate")
    rec = engine.simulate(presets.preset(name), duration=5.0, fs=10_000.0)
    switch = rec.by_role("stick").values > 0.5
    disc = rec.by_role("disc_accel").values if "disc_accel" in rec.roles else None
    found = stick_phases(rec.by_role("pad_accel").values, disc, rec.by_role("pad_accel").fs)
    assert abs(found.stick_fraction - switch.mean()) <= 0.002
    truth = stick_from_mask(switch, rec.by_role("stick").fs)
    assert found.breakaways.size == truth.breakaways.size >= 1
    assert np.max(np.abs(found.breakaways - truth.breakaways)) <= 2e-4


def test_mean_durations_and_counts():
    truth = rig_recording()
    found = stick_phases(truth.pad, truth.disc, truth.fs)
    true_stick = truth.breakaways[1:] - truth.stick_starts[:-1]
    true_slip = truth.stick_starts - truth.breakaways
    assert found.mean_stick_s == pytest.approx(true_stick.mean(), abs=5e-4)
    assert found.mean_slip_s == pytest.approx(true_slip.mean(), abs=5e-4)
    edges = np.flatnonzero(np.diff(np.r_[0, truth.stick.astype(int), 0]))
    lengths = edges[1::2] - edges[::2]
    true_phases = np.count_nonzero(lengths >= 1e-3 * truth.fs)  # min_stick_s = 1 ms
    assert found.n_stick_phases == true_phases


def test_relative_velocity_is_zero_in_stick_and_negative_in_slip():
    truth = rig_recording()
    found = stick_phases(truth.pad, truth.disc, truth.fs)
    v_b = 0.05  # the generator's disc speed: slip velocity peaks near 2 v_b ... 3 v_b
    assert np.percentile(np.abs(found.rel_vel[truth.stick]), 99) < 0.05 * v_b
    slip = ~truth.stick
    # sign: pad - disc; in slip the spring pulls the pad back against the disc's motion
    assert np.median(found.rel_vel[slip]) < -0.5 * v_b


def test_velocity_channels_work_too():
    truth = rig_recording(seed=5)
    dt = 1 / truth.fs
    pad_vel = np.cumsum(truth.pad) * dt  # an (offset-drifting) velocity sensor
    disc_vel = np.cumsum(truth.disc) * dt
    found = stick_phases(pad_vel, disc_vel, truth.fs, kind="vel")
    assert abs(found.stick_fraction - truth.stick.mean()) <= 0.02
    assert found.stick_slip_frequency_hz == pytest.approx(_true_rate(truth.breakaways),
                                                          rel=0.01)


def test_confidence_falls_as_the_noise_rises():
    truths = [rig_recording(noise_ratio=r) for r in (0.02, 0.05, 0.1, 0.2, 0.4)]
    found = [stick_phases(t.pad, t.disc, t.fs) for t in truths]
    conf = [f.confidence for f in found]
    assert all(a > b for a, b in itertools.pairwise(conf))
    assert conf[-1] < 0.4
    # the detection smoothing keeps the answers at four times the tested noise
    assert found[3].breakaways.size == truths[3].breakaways.size
    assert abs(found[3].stick_fraction - truths[3].stick.mean()) <= 0.005


def test_intermittent_groan_gives_episodes():
    # holds: the disc pauses for 2 s and 3 s (car stopped), stick all along
    truth = rig_recording(duration=4.0, holds=[(20, 2.0), (45, 3.0)])
    found = stick_phases(truth.pad, truth.disc, truth.fs)
    assert abs(found.stick_fraction - truth.stick.mean()) <= 0.02
    assert np.max(np.abs(found.breakaways - truth.breakaways)) <= 1e-3
    episodes = groan_episodes(found)
    assert [e.n_cycles for e in episodes] == [20, 25, 15]
    groups = np.split(truth.breakaways, [20, 45])
    for ep, group in zip(episodes, groups):
        assert ep.start_s <= group[0] and ep.end_s >= group[-1]
        assert ep.stick_slip_frequency_hz == pytest.approx(_true_rate(group), rel=0.01)
        assert 0 < ep.stick_fraction < 1 and ep.rms > 0
    # an episode ends when the last slip ends (the hold begins)
    assert episodes[0].end_s == pytest.approx(truth.stick_starts[19], abs=1e-3)


def test_pure_sliding_vibration_has_no_stick():
    fs = 10_000.0
    t = np.arange(int(2 * fs)) / fs
    rng = np.random.default_rng(0)
    pad = 5 * np.sin(2 * np.pi * 30 * t) + 2 * np.sin(2 * np.pi * 71 * t) \
        + 0.1 * rng.standard_normal(t.size)
    found = stick_phases(pad, None, fs)
    assert found.stick_fraction < 0.02
    assert found.stick_slip_frequency_hz < 1.0


def test_rel_vel_and_mask_routes():
    fs = 1000.0
    t = np.arange(2000) / fs
    v = np.clip(np.sin(2 * np.pi * 5 * t + 0.01), 0, None)  # v = 0 half of the time
    from_v = stick_from_rel_vel(v, fs)
    assert from_v.stick_fraction == pytest.approx(0.5, abs=0.02)
    assert from_v.stick_slip_frequency_hz == pytest.approx(5.0, rel=0.01)
    mask = v == 0
    from_mask = stick_from_mask(mask, fs, t0=10.0)
    assert from_mask.stick_fraction == pytest.approx(mask.mean())
    assert from_mask.breakaways[0] == pytest.approx(10.0 + 0.2, abs=1.5 / fs)


@pytest.mark.parametrize("pad,disc,kwargs", [
    (np.ones(1000), np.ones(1000), {}),
    (np.r_[np.zeros(500), np.nan, np.zeros(499)], None, {}),
    (np.zeros((10, 10)), None, {}),
    (np.random.default_rng(0).standard_normal(1000), np.zeros(999), {}),
    (np.random.default_rng(0).standard_normal(1000), None, {"kind": "jerk"}),
    (np.random.default_rng(0).standard_normal(1000), None, {"enter_sigma": 6.0}),
    (np.random.default_rng(0).standard_normal(10), None, {}),
])
def test_bad_input_raises(pad, disc, kwargs):
    with pytest.raises(GroanlabError):
        stick_phases(pad, disc, 1000.0, **kwargs)


def _ramp_breakaway_recording(fs: float = 25_600.0, period: float = 1 / 220.0,
                              stick: float = 0.4, v_max: float = 0.03,
                              noise: float = 0.4, seed: int = 5):
    """Pad acceleration (m/s^2) of stick-slip whose slips start without a jump, as with a
    friction law continuous at zero slip speed (Stribeck's mu(0+) = mu_H): the relative
    velocity of a slip of length T is ``v = 27/4 v_max s^2 (1 - s)``, ``s = t / T``, so
    the acceleration grows from 0 at the breakaway and jumps from ``-27/4 v_max / T``
    to 0 at the stick onset; white noise of ``noise`` RMS. Also the exact breakaway
    times (s) and stick fraction."""
    n = round(1.0 * fs)
    t = np.arange(n) / fs
    phase = (t % period) / period  # stick for phase < stick, slip after
    s = np.clip((phase - stick) / (1.0 - stick), 0.0, 1.0)
    slip_s = (1.0 - stick) * period
    acc = 27.0 / 4.0 * v_max / slip_s * (2 * s - 3 * s**2) * (phase >= stick)
    acc += np.random.default_rng(seed).normal(0.0, noise, n)
    breaks = np.arange(stick * period, t[-1] - period, period)
    return acc, breaks, stick


def test_breakaways_that_ramp_up_are_found_at_the_foot_of_the_ramp():
    """Half the ramp's peak would come 0.1 of a slip late (0.27 ms here)."""
    acc, breaks, stick = _ramp_breakaway_recording()
    found = stick_phases(acc, None, 25_600.0)
    inside = found.breakaways[(found.breakaways > breaks[0] - 1e-3)
                              & (found.breakaways < breaks[-1] + 1e-3)]
    assert inside.size == breaks.size
    late = inside - breaks
    assert np.max(np.abs(late)) <= 0.06e-3  # a slip lasts 2.7 ms
    assert abs(found.stick_fraction - stick) <= 0.01


def test_edges_of_slips_of_a_few_samples_sit_on_their_jumps():
    """287 Hz Coulomb stick-slip at 10 kHz, 5.6-sample slips, through a causal 8th-order
    Butterworth anti-alias filter (tests/signal/sensor_chain.py): the detection smoothing
    spreads each slip, and the half-way crossings of its lowered lobes lie outside it
    (stick fraction 0.78 on the decided edges); placed on the less-smoothed signal, both
    edges carry the same chain delay and the stick fraction is the true one (0.836
    against 0.840)."""
    fs = 10_000.0
    pad, stick, breaks = stick_slip(f_ss=287.0, stick_fraction=0.84, duration=0.5, fs=fs,
                                    f_n=12_000.0, snr_db=30.0)
    found = stick_phases(pad, None, fs)
    assert found.n_stick_phases >= 142  # of 144
    assert abs(found.stick_fraction - stick.mean()) <= 0.01
    decided = found.decision()
    assert decided.n_stick_phases == found.n_stick_phases
    assert abs(decided.stick_fraction - stick.mean()) > 0.04  # what the placement corrects
    inside = found.breakaways[(found.breakaways > breaks[0] - 1e-3)
                              & (found.breakaways < breaks[-1] + 1e-3)]
    late = inside[:, None] - breaks[None, :]
    late = late[np.arange(inside.size), np.argmin(np.abs(late), axis=1)]
    assert np.all((late >= 0.0) & (late <= 0.25e-3))  # the filter's delay
    assert np.ptp(late) <= 1.0 / fs  # within a sample of one another


def test_settings_of_another_recording_are_used_and_still_find_the_exact_phases():
    from groanlab.signal import conditioning
    from groanlab.signal.stickslip import detected_with

    other = rig_recording(**CASES["random static friction"])
    chosen = stick_phases(other.pad, other.disc, other.fs)
    truth = rig_recording()
    lowpass = 0.7 * chosen.lowpass_hz  # not what this record would choose itself
    settings = conditioning.Conditioned(
        hum=np.zeros(0), hum_hz=(), lowpass_hz=lowpass, resonance_hz=None,
        noise_gain=conditioning.noise_gain(truth.fs, lowpass))
    own = stick_phases(truth.pad, truth.disc, truth.fs)
    assert own.lowpass_hz != pytest.approx(lowpass, rel=0.05)
    found = stick_phases(truth.pad, truth.disc, truth.fs, settings=settings)
    assert found.lowpass_hz == lowpass
    assert found.hum_hz == ()
    assert abs(found.stick_fraction - truth.stick.mean()) <= 0.02
    assert found.breakaways.size == truth.breakaways.size
    assert np.max(np.abs(found.breakaways - truth.breakaways)) <= 1e-3
    with detected_with(settings):
        through = stick_phases(truth.pad, truth.disc, truth.fs)
    np.testing.assert_array_equal(through.intervals, found.intervals)
    assert stick_phases(truth.pad, truth.disc, truth.fs).lowpass_hz == own.lowpass_hz
