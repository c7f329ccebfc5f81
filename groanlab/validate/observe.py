"""What the metrics need from one analysis, taken out once for measured and model alike.

An :class:`Observation` holds an :class:`~groanlab.analysis.Analysis` together with the
analysed sensor accelerations high-passed exactly as the analysis filtered them (same
cutoff, order and edge handling), the relative-velocity trace of the stick detector and
the sample indices of the breakaways, which bound the stick-slip cycles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.analysis import Analysis
from groanlab.recording import Recording
from groanlab.signal.filters import fill_nonfinite, highpass, lowpass
from groanlab.signal.hum import subtract_lines
from groanlab.validate.sensor import SENSOR_ROLES


@dataclass(frozen=True)
class Observation:
    """One analysed recording as the metrics see it.

    Attributes
    ----------
    analysis : Analysis
        The full analysis.
    features : dict
        Its scalar features (``stick_slip_frequency_hz``, ``stick_fraction`` ...).
    accel : dict
        Sensor role -> high-passed (and band-limited, see :func:`observe`) acceleration
        (m/s²) on the analysed samples.
    fs : float
        Sample rate (Hz).
    highpass_hz : float
        High-pass cutoff the analysis used (Hz).
    rel_vel : ndarray or None
        Relative velocity from the stick detector (m/s).
    cycle_starts : ndarray of int
        Sample indices of the breakaways.
    """

    analysis: Analysis
    features: dict[str, Any]
    accel: dict[str, np.ndarray]
    fs: float
    highpass_hz: float
    rel_vel: np.ndarray | None
    cycle_starts: np.ndarray


def observe(analysis: Analysis, rec: Recording, *, lowpass_hz: float | None = None,
            hum_hz: tuple[float, ...] = ()) -> Observation:
    """The :class:`Observation` of ``analysis``, which analysed the samples of ``rec``.

    The accelerations the metrics compare have the tones at ``hum_hz`` (Hz) subtracted
    (:func:`~groanlab.signal.hum.subtract_lines`) and are band-limited at ``lowpass_hz``
    (Butterworth of the analysis' order, zero phase); the analysis itself is not
    affected.
    """
    settings = analysis.settings
    fs, cutoff, order = float(settings["fs"]), float(settings["highpass_hz"]), settings["order"]
    accel = {}
    for role in SENSOR_ROLES:
        if role in rec.roles:
            sig = rec.by_role(role)
            values = fill_nonfinite(sig.values, sig.t)  # as the analysis did
            if hum_hz:
                values = subtract_lines(values, fs, hum_hz)
            accel[role] = highpass(values, fs, cutoff, order=order, edges="mirror")
            if lowpass_hz is not None and cutoff < lowpass_hz < fs / 2:
                accel[role] = lowpass(accel[role], fs, lowpass_hz, order=order)
    stick = analysis.stick
    rel_vel = None if stick is None else stick.rel_vel
    t0 = rec.by_role("pad_accel").t0
    starts = np.round((analysis.breakaways - t0) * fs).astype(int)
    return Observation(analysis, dict(analysis.features), accel, fs, cutoff, rel_vel, starts)
