"""Signal and Recording: time bases, windows, resampling, pandas round trip, merge."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.errors import ChannelError, GroanlabError
from groanlab.io.roles import guess_role
from groanlab.recording import Recording, Signal, uniform_rate


def ramp(name="a", n=101, fs=100.0, t0=0.0, **kw):
    return Signal(name, np.arange(n, dtype=float), fs=fs, t0=t0, unit="m/s^2", **kw)


def test_uniform_signal_time_base():
    s = ramp(n=11, fs=10.0, t0=0.5)
    assert s.is_uniform and s.n == 11
    np.testing.assert_allclose(s.t, 0.5 + np.arange(11) / 10)
    assert s.t_end == pytest.approx(1.5) and s.duration == pytest.approx(1.0)


def test_signal_is_immutable_and_does_not_freeze_caller_array():
    x = np.zeros(5)
    s = Signal("x", x, fs=1.0)
    with pytest.raises(ValueError):
        s.values[0] = 1.0
    x[0] = 2.0  # caller's array stays writable
    with pytest.raises(AttributeError):
        s.name = "y"


def test_from_times_detects_uniform_and_nonuniform():
    t = np.arange(100) / 1000 + 3.0
    assert Signal.from_times("u", t, np.ones(100)).fs == pytest.approx(1000)
    t2 = np.sort(np.random.default_rng(0).uniform(0, 1, 50))
    s = Signal.from_times("n", t2, np.ones(50))
    assert not s.is_uniform and s.t0 == t2[0]
    assert uniform_rate(np.array([0.0, 1.0, 3.0])) is None


def test_bad_construction_is_a_clear_error():
    with pytest.raises(GroanlabError, match="exactly one of fs or time"):
        Signal("x", [1, 2], fs=1.0, time=[0, 1])
    with pytest.raises(GroanlabError, match="2 times for 3 samples"):
        Signal("x", [1, 2, 3], time=[0, 1])
    with pytest.raises(GroanlabError, match="sample rate"):
        Signal("x", [1, 2, 3], fs=-1)


@pytest.mark.parametrize("uniform", [True, False])
def test_window_is_inclusive_and_keeps_times(uniform):
    s = ramp(n=101, fs=100.0)
    if not uniform:
        s = Signal("a", s.values, time=s.t)
    w = s.window(0.2, 0.5)
    np.testing.assert_allclose(w.t, np.arange(20, 51) / 100)
    np.testing.assert_array_equal(w.values, np.arange(20, 51))
    assert "window" in w.history[-1]
    assert s.window(2.0, 3.0).n == 0
    with pytest.raises(GroanlabError, match="after"):
        s.window(0.5, 0.2)


def test_resample_linear_is_exact_on_a_ramp():
    t = np.sort(np.random.default_rng(1).uniform(0, 1, 400))
    s = Signal.from_times("r", t, 2.0 * t + 1.0)
    r = s.resample(200.0)
    assert r.is_uniform and r.fs == 200.0
    np.testing.assert_allclose(r.values, 2.0 * r.t + 1.0, rtol=1e-12)


def test_integrate_and_units_and_history():
    fs = 1000.0
    t = np.arange(2000) / fs
    a = Signal("acc", np.cos(2 * np.pi * 5 * t), fs=fs, unit="m/s^2")
    v = a.integrate()
    assert v.unit == "m/s"
    np.testing.assert_allclose(v.values, np.sin(2 * np.pi * 5 * t) / (2 * np.pi * 5), atol=1e-5)
    assert v.history == ("integrate (trapezoidal)",)


def test_recording_access_and_missing_channel_message():
    rec = Recording([ramp("a", meta={"role": "pad_accel"}), ramp("b")], {"source": "x.csv"})
    assert rec.names == ["a", "b"] and len(rec) == 2 and "a" in rec
    assert rec.by_role("pad_accel").name == "a"
    with pytest.raises(ChannelError, match=r"no channel 'zz' in x.csv \(channels: a, b\)"):
        rec["zz"]
    with pytest.raises(ChannelError, match="role 'disc_accel'"):
        rec.by_role("disc_accel")
    with pytest.raises(GroanlabError, match="duplicate"):
        Recording([ramp("a"), ramp("a")])


def test_dataframe_round_trip_same_and_mixed_time_bases():
    rec = Recording([ramp("a", meta={"role": "pad_accel"}), ramp("b")], {"start_ns": 5})
    back = Recording.from_dataframe(rec.to_dataframe())
    assert back.names == ["a", "b"] and back["a"].unit == "m/s^2"
    assert back["a"].role == "pad_accel" and back.start_ns == 5
    np.testing.assert_array_equal(back["b"].values, rec["b"].values)
    assert back["b"].fs == pytest.approx(100.0)
    mixed = Recording([ramp("a", n=11, fs=10.0), ramp("b", n=5, fs=4.0)])
    df = mixed.to_dataframe()
    back = Recording.from_dataframe(df)
    assert back["a"].n == 11 and back["b"].n == 5
    np.testing.assert_allclose(back["b"].t, np.arange(5) / 4)


def test_recording_resample_onto_common_base():
    rec = Recording([ramp("a", n=101, fs=100.0), ramp("b", n=21, fs=20.0, t0=0.1)])
    r = rec.resample()
    assert {s.fs for s in r} == {100.0}
    assert r["a"].t0 == pytest.approx(0.1) and r["a"].t_end == pytest.approx(1.0)
    np.testing.assert_allclose(r["b"].values, (r["b"].t - 0.1) * 20, atol=1e-9)


def test_merge_aligns_on_absolute_time():
    a = Recording([ramp("a", n=10, fs=10.0)], {"start_ns": 2_000_000_000})
    b = Recording([ramp("b", n=10, fs=10.0)], {"start_ns": 1_500_000_000})
    m = a.merge(b)
    assert m.start_ns == 1_500_000_000
    assert m["a"].t0 == pytest.approx(0.5) and m["b"].t0 == pytest.approx(0.0)
    with pytest.raises(GroanlabError, match="both recordings"):
        a.merge(a)


@pytest.mark.parametrize("name,role", [
    ("Pad accel X [m/s^2]", "pad_accel"), ("/pad/imu:linear_acceleration.x", "pad_accel"),
    ("disc_acc", "disc_accel"), ("Fnorm", "friction_force"), ("brake pressure", "brake_pressure"),
    ("wheel speed", "wheel_speed"), ("rel_vel", "rel_vel"), ("temperature", "temperature"),
    ("coolant flow", None),
])
def test_guess_role(name, role):
    assert guess_role(name) == role


def test_signals_and_recordings_pickle_for_worker_processes():
    import pickle

    rec = Recording([ramp("a", meta={"role": "pad_accel"}),
                     Signal("n", [1.0, 2.0], time=[0.0, 0.3], history=("x",))],
                    {"source": "f.csv", "start_ns": 7})
    back = pickle.loads(pickle.dumps(rec))
    assert back.names == rec.names and back.meta["start_ns"] == 7
    assert back["a"].role == "pad_accel" and back["a"].fs == 100.0
    np.testing.assert_array_equal(back["n"].t, [0.0, 0.3])
    assert back["n"].history == ("x",)


@pytest.mark.parametrize("name,unit,role", [
    ("/pad/imu:angular_velocity.x", "rad/s", None),
    ("/pad/imu:linear_acceleration.x", "m/s^2", "pad_accel"),
    ("pad vel", "m/s", "pad_vel"),
    ("Pad accel X", "V", "pad_accel"),   # raw output: the analysis asks for a calibration
    ("pad accel", "N", None),
    ("/disc/imu:angular_velocity_covariance[0]", "", None),   # IMU covariance, not disc_vel
    ("/pad/imu:linear_acceleration_covariance[0]", "", None),
])
def test_guess_role_checks_the_unit(name, unit, role):
    assert guess_role(name, unit) == role
