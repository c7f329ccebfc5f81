"""What both sides go through before they are compared: hum tones out, the band kept.

A recording measured through a chain (mounting resonance, anti-alias filter, mains
hum, noise) differs from the model's sensors where the chain acts. Rather than guess
the chain and apply it to the model, validation compares only where the chain does
not act, and treats both sides alike (one :class:`Conditioning`, found once on the
measurement):

- the stick detector gets both sides as recorded, or both with the hum tones
  subtracted, whichever of the two detections of the *measurement* is the more
  confident (``stick_confidence``, :attr:`Conditioning.detect_hum_free`, decided in
  :func:`groanlab.validate.compare.alongside`). The detector takes hum out itself,
  fitted in the stick samples, where the contact's relative acceleration is known to be
  zero (:mod:`groanlab.signal.conditioning`); a tone fitted over the whole record
  instead takes a share of a stick-slip line next to a mains multiple with it (a 49 Hz
  fundamental beside 50 Hz hum) and leaves the detector a beat in the stick phases.
  Strong hum (a third of the signal's RMS) can hide the stick phases from the
  detector's own search, and there the tones subtracted first are the better input;
- the hum lines of the measured sensors (:func:`groanlab.signal.hum.hum_lines`: lines
  within 0.5 % of a mains multiple that no stick-slip harmonic explains) are fitted as
  stationary tones and subtracted from the accelerations the metrics compare, measured
  *and* simulated (:func:`~groanlab.signal.hum.subtract_lines`, in
  :mod:`groanlab.validate.observe`), and the spectral metrics leave those bins out;
- the metrics compare both within the spectral band, below ``min(groan_band_hz[1],
  ANTI_ALIAS_FRACTION · fs)`` (:func:`spectral_band`): the accelerations they compare
  are low-passed there (:mod:`groanlab.validate.observe`), so a mounting resonance above
  it and the anti-alias roll-off are out of the comparison.

:func:`condition` subtracts the lines from the samples (``detect_hum_free``) or marks
the recording with them (``meta["compared_hum_hz"]``) for the compared accelerations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from groanlab.recording import Recording
from groanlab.signal.conditioning import Conditioned, noise_gain
from groanlab.signal.filters import fill_nonfinite
from groanlab.signal.hum import hum_lines, subtract_lines
from groanlab.validate.sensor import SENSOR_ROLES

#: The groan band (Hz): where creep groan and its harmonics are looked for.
GROAN_BAND_HZ: tuple[float, float] = (10.0, 1000.0)
#: Share of the sample rate below which an anti-alias filter leaves the signal alone.
ANTI_ALIAS_FRACTION = 0.4
#: Relative distance within which a hum line is on the measured stick-slip series.
MOTION_LINE_TOLERANCE = 0.005
#: Metadata key of the hum lines (Hz) to subtract from a recording's compared accelerations.
COMPARED_HUM_KEY = "compared_hum_hz"
#: Metadata key of the stick detector's settings a recording is to be detected with.
DETECTION_KEY = "stick_detection"


@dataclass(frozen=True)
class Conditioning:
    """The conditioning of both sides and the spectral band the metrics use.

    Attributes
    ----------
    hum_hz : tuple of float
        Hum lines taken out (Hz).
    lowpass_hz : float
        Low-pass cutoff (Hz) of the accelerations the metrics compare, the top of the
        spectral band.
    band_hz : (float, float)
        Spectral band of the metrics (Hz): the groan band, above the analysis high-pass,
        below the low-pass.
    noise_density : dict
        Sensor role -> one-sided PSD of the measured channel's white-noise floor,
        ``2 σ² / fs`` ((m/s²)²/Hz), σ of :func:`groanlab.validate.compare.noise_floors`
        (empty until the measurement's stick detection is known).
    detect_hum_free : bool
        Whether the stick detector gets both sides with the hum tones subtracted (else
        as recorded; the compared accelerations are hum-free either way).
    detection : dict
        The stick detector's settings chosen on the measurement, which the model's side
        is detected with (:func:`detected_as`): ``lowpass_hz`` (its smoothing) and
        ``resonance_hz`` (empty until the measurement's stick detection is known).
    """

    hum_hz: tuple[float, ...]
    lowpass_hz: float
    band_hz: tuple[float, float]
    noise_density: dict[str, float] = field(default_factory=dict)
    detect_hum_free: bool = False
    detection: dict[str, float | None] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready settings (Hz, (m/s²)²/Hz)."""
        return {"hum_hz": list(self.hum_hz), "lowpass_hz": self.lowpass_hz,
                "band_hz": list(self.band_hz), "noise_density": dict(self.noise_density),
                "detect_hum_free": self.detect_hum_free, "detection": dict(self.detection)}


def spectral_band(fs: float, highpass_hz: float,
                  groan_band_hz: tuple[float, float] = GROAN_BAND_HZ) -> tuple[float, float]:
    """The band (Hz) where spectra are compared: groan band, above the high-pass, below
    the anti-alias region."""
    top = min(groan_band_hz[1], ANTI_ALIAS_FRACTION * fs)
    low = max(groan_band_hz[0], highpass_hz)
    return (low, top) if top > low else (highpass_hz, ANTI_ALIAS_FRACTION * fs)


def find_conditioning(measured: Recording, highpass_hz: float,
                      groan_band_hz: tuple[float, float] = GROAN_BAND_HZ) -> Conditioning:
    """The :class:`Conditioning` of a measured recording (hum of any sensor channel)."""
    pad = measured.by_role("pad_accel")
    band = spectral_band(pad.rate, highpass_hz, groan_band_hz)
    lines: set[float] = set()
    for role in SENSOR_ROLES:
        if role in measured.roles:
            sig = measured.by_role(role)
            lines |= set(hum_lines(fill_nonfinite(sig.values, sig.t), sig.rate,
                                   f_max=band[1]))
    merged: list[float] = []
    for line in sorted(lines):  # the same line seen on two sensors a bin apart: once
        if not merged or line - merged[-1] > 1.0:
            merged.append(line)
    return Conditioning(tuple(merged), band[1], band, {})


def without_motion_lines(conditioning: Conditioning, stick_slip_hz: float | None
                         ) -> Conditioning:
    """``conditioning`` without the hum lines that are the measured stick-slip series'.

    When the measured stick-slip frequency (breakaways per second) is itself within
    :data:`MOTION_LINE_TOLERANCE` of a hum line, a mains multiple, the spectrum cannot
    tell hum from motion on that series: every harmonic of it is a mains multiple too
    (a 250 Hz stick-slip beside 50 Hz mains), and a tone fitted there is the groan's
    own line, taken out of both sides' compared accelerations. Those lines stay; the
    others (the mains fundamental and multiples off the series) are hum.
    """
    if not stick_slip_hz or not math.isfinite(stick_slip_hz) or not conditioning.hum_hz:
        return conditioning

    def on_series(line: float) -> bool:
        k = max(1, round(line / stick_slip_hz))
        return abs(line / k - stick_slip_hz) <= MOTION_LINE_TOLERANCE * stick_slip_hz

    if not any(abs(h - stick_slip_hz) <= MOTION_LINE_TOLERANCE * stick_slip_hz
               for h in conditioning.hum_hz):
        return conditioning
    return replace(conditioning,
                   hum_hz=tuple(h for h in conditioning.hum_hz if not on_series(h)))


def condition(rec: Recording, conditioning: Conditioning) -> Recording:
    """``rec`` as the stick detector and the metrics get it.

    With ``detect_hum_free`` the hum tones are subtracted from its sensor channels;
    otherwise the samples stay as recorded and the lines go to
    ``meta["compared_hum_hz"]``, which :func:`groanlab.validate.observe.observe`
    subtracts from the sensor accelerations the metrics compare.
    """
    if not conditioning.hum_hz:
        return rec
    if not conditioning.detect_hum_free:
        return Recording(list(rec), {**rec.meta, COMPARED_HUM_KEY: list(conditioning.hum_hz)})
    out = []
    step = f"hum tones subtracted at {', '.join(f'{h:g}' for h in conditioning.hum_hz)} Hz"
    for sig in rec:
        if sig.role not in SENSOR_ROLES:
            out.append(sig)
            continue
        values = subtract_lines(fill_nonfinite(sig.values, sig.t), sig.rate,
                                conditioning.hum_hz)
        out.append(sig.derive(values, step))
    return Recording(out, dict(rec.meta))


def compared_hum(rec: Recording) -> tuple[float, ...]:
    """The hum lines (Hz) :func:`condition` marked ``rec`` with (none if unmarked)."""
    return tuple(float(h) for h in rec.meta.get(COMPARED_HUM_KEY, ()))


def detected_as(rec: Recording, conditioning: Conditioning) -> Recording:
    """``rec`` marked to be stick-detected with the measurement's detector settings
    (``conditioning.detection``; unmarked without them): the same smoothing on both
    sides, as the same filters are set on both channels of an analyser."""
    if not conditioning.detection.get("lowpass_hz"):
        return rec
    return Recording(list(rec), {**rec.meta, DETECTION_KEY: dict(conditioning.detection)})


def given_detection(rec: Recording, fs: float) -> Conditioned | None:
    """The detector settings :func:`detected_as` marked ``rec`` with, for
    :func:`groanlab.signal.stickslip.stick_phases` at the sample rate ``fs`` (Hz)
    (None if unmarked)."""
    given = rec.meta.get(DETECTION_KEY)
    if not given or not given.get("lowpass_hz"):
        return None
    cutoff = float(given["lowpass_hz"])
    return Conditioned(hum=np.zeros(0), hum_hz=(), lowpass_hz=cutoff,
                       resonance_hz=given.get("resonance_hz"),
                       noise_gain=noise_gain(fs, cutoff))
