"""Property tests: the signal functions on arbitrary finite input."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from groanlab.errors import GroanlabError
from groanlab.signal import filters, spectral
from groanlab.signal.slipevents import force_events
from groanlab.signal.stickslip import stick_phases

FS = 1000.0
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
arrays = hnp.arrays(np.float64, st.integers(min_value=1, max_value=600), elements=finite)
PROFILE = settings(max_examples=40, deadline=None,
                   suppress_health_check=[HealthCheck.too_slow])


@PROFILE
@given(x=hnp.arrays(np.float64, 300, elements=finite),
       y=hnp.arrays(np.float64, 300, elements=finite),
       a=st.floats(-10, 10), b=st.floats(-10, 10),
       edges=st.sampled_from(filters.EDGES))
def test_highpass_is_linear_and_keeps_the_shape(x, y, a, b, edges):
    f = lambda z: filters.highpass(z, FS, 20.0, order=4, edges=edges)  # noqa: E731
    combined = f(a * x + b * y)
    assert combined.shape == x.shape
    scale = 1.0 + np.max(np.abs(a * x)) + np.max(np.abs(b * y))
    assert np.max(np.abs(combined - (a * f(x) + b * f(y)))) <= 1e-8 * scale


@PROFILE
@given(x=arrays)
def test_signal_functions_return_or_raise_groanlab_error(x):
    for call in (lambda: filters.lowpass(x, FS, 100.0),
                 lambda: filters.integrate(x, FS, highpass_hz=5.0),
                 lambda: spectral.welch_psd(x, FS)):
        try:
            out = call()
        except GroanlabError:
            continue
        parts = out if isinstance(out, tuple) else (out,)
        assert all(np.all(np.isfinite(p)) for p in parts)


@PROFILE
@given(x=hnp.arrays(np.float64, st.integers(64, 600), elements=finite))
def test_psd_features_are_bounded(x):
    f, S = spectral.welch_psd(x, FS)
    assert np.all(S >= 0)
    r = spectral.band_power_ratio(f, S, f_band=200.0)
    assert np.isnan(r) or -1e-12 <= r <= 1 + 1e-12
    c = spectral.spectral_centroid(f, S)
    assert np.isnan(c) or 0 <= c <= FS / 2


@PROFILE
@given(pad=arrays, disc_gain=st.floats(-2, 2))
def test_stick_fraction_is_a_fraction_or_a_clear_error(pad, disc_gain):
    disc = disc_gain * pad[::-1].copy()
    try:
        found = stick_phases(pad, disc, FS)
    except GroanlabError:
        return
    assert 0.0 <= found.stick_fraction <= 1.0
    assert 0.0 <= found.confidence <= 1.0
    assert found.mask.shape == pad.shape
    assert np.all(np.diff(found.intervals.ravel()) >= 0)  # ordered, not overlapping
    assert found.stick_slip_frequency_hz >= 0


@PROFILE
@given(force=arrays)
def test_force_events_are_ordered_or_a_clear_error(force):
    try:
        ev = force_events(force, FS)
    except GroanlabError:
        return
    assert np.all(ev.troughs >= ev.peaks)
    assert np.all(np.diff(ev.peaks) > 0)
    assert np.all(ev.drops > 0)
