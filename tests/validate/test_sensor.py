"""The sensor view: noise, offset, drift, quantisation and clipping as specified."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.errors import DataQualityWarning, GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.validate.sensor import sensor_errors, sensor_view

FS = 2000.0


def sim_rec():
    t = np.arange(20_000) / FS
    sigs = [Signal("pad_accel", np.sin(2 * np.pi * 5 * t), "m/s^2", fs=FS,
                   meta={"role": "pad_accel"}),
            Signal("disc_accel", 0.5 * np.cos(2 * np.pi * 5 * t), "m/s^2", fs=FS,
                   meta={"role": "disc_accel"}),
            Signal("rel_vel", t * 0, "m/s", fs=FS, meta={"role": "rel_vel"})]
    return Recording(sigs, {"model": "test", "synthetic": True})


def test_without_errors_the_view_is_the_sensor_channels_unchanged():
    rec = sim_rec()
    view = sensor_view(rec)
    assert view.names == ["pad_accel", "disc_accel"]
    np.testing.assert_array_equal(view["pad_accel"].values, rec["pad_accel"].values)
    assert view.meta["model"] == "test" and view.meta["sensor"]["seed"] is None


def test_errors_have_the_requested_statistics():
    rec = sim_rec()
    view = sensor_view(rec, noise_rms={"pad_accel": 0.1, "disc_accel": 0.02},
                       offset={"pad_accel": 0.5}, drift=0.01, seed=7)
    t = rec["pad_accel"].t
    err = view["pad_accel"].values - rec["pad_accel"].values
    resid = err - 0.5 - 0.01 * t
    assert np.mean(resid) == pytest.approx(0.0, abs=3 * 0.1 / np.sqrt(t.size))
    assert np.std(resid) == pytest.approx(0.1, rel=0.03)
    # a least-squares line through the error recovers offset and drift
    slope, intercept = np.polyfit(t, err, 1)
    assert slope == pytest.approx(0.01, abs=1e-3) and intercept == pytest.approx(0.5, abs=0.01)
    disc = view["disc_accel"].values - rec["disc_accel"].values - 0.01 * t
    assert np.std(disc) == pytest.approx(0.02, rel=0.03)
    again = sensor_view(rec, noise_rms=0.1, seed=7)["pad_accel"].values
    other = sensor_view(rec, noise_rms=0.1, seed=8)["pad_accel"].values
    assert np.array_equal(again, sensor_view(rec, noise_rms=0.1, seed=7)["pad_accel"].values)
    assert not np.array_equal(again, other)


def test_quantisation_step_and_clipping():
    t = np.arange(1000) / FS
    x = np.linspace(-3, 3, 1000)
    y, clipped = sensor_errors(x, t, bits=8, full_scale=2.0)
    step = 4.0 / 256
    np.testing.assert_allclose(y / step, np.round(y / step), atol=1e-9)
    assert np.max(np.abs(y - np.clip(x, -2, 2))) <= step / 2 + 1e-12
    assert clipped == np.count_nonzero(np.abs(x) > 2)
    with pytest.warns(DataQualityWarning, match="clipped"):
        sensor_view(sim_rec(), full_scale=0.8)


def test_bad_sensor_options_are_errors():
    with pytest.raises(GroanlabError, match="full_scale"):
        sensor_view(sim_rec(), bits=16)
    with pytest.raises(GroanlabError, match="unknown role"):
        sensor_view(sim_rec(), offset={"rel_vel": 1.0})
    with pytest.raises(GroanlabError, match="noise_rms"):
        sensor_view(sim_rec(), noise_rms=-1.0)
