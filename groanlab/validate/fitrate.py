"""The sample rate a fit works at: the recording decimated as far as its metrics allow.

A fit evaluates the cost tens to hundreds of times, and every evaluation simulates,
conditions and analyses the whole window at the recording's rate. The metrics look at
the spectral band (at most ``GROAN_BAND_HZ[1]`` = 1 kHz) and at stick and slip
durations, so a 25.6 kHz export carries ten times the samples they need. A fit
therefore decimates the measured sensors once (zero-phase FIR anti-alias filter, an
integer factor) to the lowest rate that keeps

- the spectral band below :data:`~groanlab.validate.conditioning.ANTI_ALIAS_FRACTION`
  of the new rate (``rate >= band_top / ANTI_ALIAS_FRACTION``), and
- :data:`SAMPLES_PER_CYCLE` samples per stick-slip cycle of the measurement (slip
  phases of a tenth of a cycle still span several samples),

and runs everything else of the fit (matched noise, hum lines, the simulated sensors,
the analysis) at that rate. ``groanlab validate`` and the fitted model's check run at
the recording's own rate.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import decimate

from groanlab.recording import Recording
from groanlab.signal.filters import fill_nonfinite
from groanlab.validate.conditioning import ANTI_ALIAS_FRACTION
from groanlab.validate.sensor import SENSOR_ROLES

#: Samples per stick-slip cycle the fit's rate keeps at least.
SAMPLES_PER_CYCLE = 80
#: Samples of the decimated window, at least (shorter windows are left at their rate).
MIN_SAMPLES = 4096


def decimation_factor(fs: float, n: int, band_top_hz: float,
                      stick_slip_hz: float) -> int:
    """The integer factor by which a fit may decimate a recording (1: keep its rate).

    Parameters
    ----------
    fs : float
        Sample rate of the recording (Hz).
    n : int
        Samples of its window.
    band_top_hz : float
        Top of the spectral band the metrics compare (Hz).
    stick_slip_hz : float
        Measured stick-slip frequency (Hz); NaN leaves the rate alone.
    """
    if not (math.isfinite(stick_slip_hz) and stick_slip_hz > 0 and band_top_hz > 0):
        return 1
    need = max(band_top_hz / ANTI_ALIAS_FRACTION, SAMPLES_PER_CYCLE * stick_slip_hz)
    return max(1, min(int(fs // need), n // MIN_SAMPLES))


def decimated(rec: Recording, factor: int) -> Recording:
    """``rec`` with its pad and disc accelerations decimated by ``factor`` (others kept).

    Zero-phase FIR anti-alias filter (``scipy.signal.decimate``, ``ftype="fir"``) before
    keeping every ``factor``-th sample; the first sample stays at its time.
    """
    if factor <= 1:
        return rec
    out = []
    for sig in rec:
        if sig.role not in SENSOR_ROLES:
            out.append(sig)
            continue
        filled = fill_nonfinite(np.asarray(sig.values, dtype=float), sig.t)
        values = decimate(filled, factor, ftype="fir", zero_phase=True)
        out.append(sig.derive(values, f"decimate x{factor} (zero-phase FIR) for the fit",
                              fs=sig.rate / factor, t0=sig.t0, time=None))
    return Recording(out, dict(rec.meta))
