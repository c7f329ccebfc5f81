"""The groan verdict and features of one analysis: one meaning in analyze, simulate, validate.

:func:`verdict` decides whether the stick phases found are stick-slip
(:mod:`groanlab.signal.evidence`) and, if not, says why and leaves no stick phase
behind; :func:`acceleration_features` computes ``groan_frequency_hz``,
``level_rms_m_s2`` and ``level_rms_g`` from a pad-acceleration PSD (the function
:func:`groanlab.engine.simulate` uses too); :func:`sound_features` the sound pressure
levels of a microphone; :func:`stick_slip_rate` the median breakaway rate inside the
episodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from groanlab._util.units import STANDARD_GRAVITY
from groanlab.analysis.methods import StickMethod
from groanlab.signal import evidence, groan, slipevents
from groanlab.signal.phases import StickPhases

#: ``groan`` is true, and episodes are listed, from this ``groan_confidence`` on.
GROAN_THRESHOLD = 0.5

#: Fewest stick-slip cycles a record should hold for its features to be trusted.
MIN_CYCLES = 10


@dataclass(frozen=True)
class Verdict:
    """Whether the stick phases found are stick-slip, and what is kept of them."""

    groan: bool
    confidence: float
    stick: StickPhases | None
    reason: str | None
    evidence: dict


def _empty(stick: StickPhases) -> StickPhases:
    """No stick phase on the same samples."""
    return StickPhases(intervals=np.empty((0, 2)), mask=np.zeros(stick.mask.size, bool),
                       fs=stick.fs, t0=stick.t0, noise=stick.noise,
                       threshold=stick.threshold, confidence=0.0, period_s=None,
                       hum_hz=stick.hum_hz, lowpass_hz=stick.lowpass_hz,
                       resonance_hz=stick.resonance_hz)


def verdict(stick: StickPhases | None, method: StickMethod, *,
            events: slipevents.ForceEvents | None = None) -> Verdict:
    """Stick-slip or not, from the stick phases of ``method``.

    The pad/disc and rel_vel routes are judged by :func:`~groanlab.signal.evidence.
    groan_probability`, the friction-force route by :func:`~groanlab.signal.evidence.
    force_probability`; a simulator's stick flag is the truth (stick-slip when it holds
    at least three breakaways and the pad neither always nor never sticks).
    """
    if stick is None:
        return Verdict(False, 0.0, None, "no channel to find stick phases in", {})
    if method is StickMethod.STICK_CHANNEL:
        n = stick.breakaways.size
        ok = n >= 3 and 0.0 < stick.stick_fraction < 1.0
        p, ev = float(ok), {"n_cycles": int(n)}
    elif method is StickMethod.FORCE_DROPS and events is not None:
        ev = evidence.force_evidence(events.smooth, events.fs, events.t0, events.peaks,
                                     events.troughs, stick.confidence)
        p = evidence.force_probability(ev)
    else:
        found = evidence.evidence(stick)
        p, ev = evidence.groan_probability(found), found.to_dict()
    if p >= GROAN_THRESHOLD:
        return Verdict(True, p, stick, None, ev)
    return Verdict(False, p, _empty(stick), _reason(stick, ev), ev)


def _reason(stick: StickPhases, ev: dict) -> str:
    """Why the stick phases found are not stick-slip (for ``stick_fraction_reason``)."""
    n = ev.get("n_cycles", 0)
    if stick.n_stick_phases == 0:
        return "no stick phase found: sliding throughout (or stick phases shorter than 3 samples)"
    if "asymmetry" in ev:
        if n < 6:
            return f"{n} force drop(s): too few for stick-slip"
        return (f"the force rises about as fast as it falls (rise/fall time "
                f"{ev['asymmetry']:.2g}): not the sawtooth of stick-slip"
                if not ev["asymmetry"] >= 3 else
                "the force drops barely exceed the noise threshold")
    if stick.stick_fraction >= 0.985:
        return "quiet throughout: no slip stands above the noise"
    if n < 6:
        return f"{n} breakaway(s): too few for stick-slip"
    weak = [name for name, test in (
        ("slips do not slide one way (the relative velocity changes sign within them)",
         ev.get("unidirectional", 1.0) < 0.8),
        ("slips do not all slide the same way", ev.get("direction", 1.0) < 0.8),
        ("slips do not end at the velocity they started from (a knock's ringing)",
         ev.get("closure", 1.0) < 0.75),
        ("breakaways are irregular", ev.get("interval_cv", 0.0) > 0.8),
        ("slips barely stand above the noise", ev.get("contrast", 1.0) < 0.25))
        if test]
    return "quiet runs found but not stick-slip: " + ("; ".join(weak) or "weak evidence")


#: An interval within this share of k >= 2 times its neighbours', which agree with each
#: other within this share too, is k cycles with k - 1 breakaways missed (the slip too
#: weak or the stick phase too short to be found).
MISSED_TOLERANCE = 0.2


def cycle_intervals(gaps: np.ndarray) -> np.ndarray:
    """Breakaway intervals (s) of one episode with each missed breakaway put back: an
    interval ``k`` times (within :data:`MISSED_TOLERANCE`) the median of its up to four
    neighbours, ``k >= 2``, stands for ``k`` intervals of a ``k``-th of it, when those
    neighbours are regular (their range within :data:`MISSED_TOLERANCE` of their median).

    A missed breakaway joins two cycles into one interval of about twice the others; in
    bursty groan, whose intervals shorten through each burst, the median over the
    episode would otherwise move by one interval per miss, towards the slow end.
    Irregular stick-slip (intervals scattered from one to the next) is left as it is: a
    long interval there is a long cycle.
    """
    gaps = np.asarray(gaps, dtype=np.float64)
    if gaps.size < 3:
        return gaps
    out = []
    for i, gap in enumerate(gaps):
        near = np.concatenate((gaps[max(0, i - 2):i], gaps[i + 1:i + 3]))
        typical = float(np.median(near))
        ratio = gap / typical
        k = round(ratio)
        regular = np.ptp(near) <= MISSED_TOLERANCE * typical
        if regular and k >= 2 and abs(ratio - k) <= MISSED_TOLERANCE * k:
            out.extend([gap / k] * k)
        else:
            out.append(gap)
    return np.asarray(out)


def stick_slip_rate(episodes: Sequence[slipevents.Episode], breakaways: np.ndarray,
                    fallback: float) -> float:
    """Median breakaway rate (Hz) inside the episodes: the median of ``1 / interval`` over
    the intervals between successive breakaways of one episode, missed breakaways put
    back (:func:`cycle_intervals`); ``fallback`` without any."""
    times = np.asarray(breakaways, dtype=np.float64)
    gaps = [cycle_intervals(np.diff(times[(times >= e.start_s) & (times <= e.end_s)]))
            for e in episodes]
    gaps = np.concatenate(gaps) if gaps else np.empty(0)
    gaps = gaps[gaps > 0]
    return float(np.median(1.0 / gaps)) if gaps.size else float(fallback)


def acceleration_features(f: np.ndarray, S: np.ndarray, band: tuple[float, float], *,
                          exclude: Sequence[float] = ()) -> dict[str, float]:
    """``groan_frequency_hz`` (peak of the pad-acceleration PSD in ``band``) and the band
    RMS ``level_rms_m_s2`` / ``level_rms_g``; hum lines in ``exclude`` (Hz) left out."""
    rms = groan.band_rms(f, S, band, exclude=exclude)
    return {"groan_frequency_hz": groan.band_peak(f, S, band, exclude=exclude),
            "level_rms_m_s2": rms, "level_rms_g": rms / STANDARD_GRAVITY}


def sound_features(f: np.ndarray, S: np.ndarray) -> dict[str, float]:
    """``spl_db`` and ``spl_dba`` (dB re 20 µPa) of a microphone's PSD (Pa²/Hz)."""
    spl, spl_a = groan.sound_pressure_levels(f, S)
    return {"spl_db": spl, "spl_dba": spl_a}


def resolution_notes(features: dict, *, df: float, duration: float) -> list[str]:
    """Warnings for frequencies below the spectral resolution and too few cycles."""
    notes = []
    for key in ("groan_frequency_hz", "stick_slip_frequency_hz", "burst_rate_hz"):
        value = features.get(key)
        if value is None or not np.isfinite(value) or value <= 0:
            continue
        if value < 3 * df:
            notes.append(f"{key} = {value:.4g} Hz is below three spectral bins "
                         f"({3 * df:.3g} Hz for a {duration:.3g} s record): not resolved")
        cycles = value * duration
        if key != "burst_rate_hz" and cycles < MIN_CYCLES:
            notes.append(f"{key} = {value:.4g} Hz: the {duration:.3g} s record holds "
                         f"{cycles:.1f} cycles, fewer than {MIN_CYCLES}")
    return notes
