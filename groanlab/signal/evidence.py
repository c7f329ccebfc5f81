"""Is it stick-slip? The evidence a set of stick phases carries, and its probability.

A detector finds quiet runs in any vibration: between the bursts of road noise, at the
turning points of a sine sweep, between impacts. Stick-slip has a signature of its own,
measured here on the stick phases found:

- every slip starts and ends at zero relative velocity and slides one way: the
  relative velocity over a slip keeps one sign (``unidirectional``: ``|∫v| / ∫|v|``,
  median over the slips, 1 for stick-slip, about 0.5 for an oscillation) and the same
  sign from slip to slip (``direction``: ``|mean sign|``), and ends where it started
  (``closure``: the ringing after a knock keeps a velocity offset);
- it repeats, though not always with one interval (a multi-slip cycle repeats a
  pattern of them): inside a burst the breakaway intervals are not wildly irregular
  (``interval_cv``, robust coefficient of variation of the intervals shorter than
  :data:`~groanlab.signal.groan.BURST_GAP` medians, at most about 0.8), and there are
  enough of them (``n_cycles``);
- the slips stand well above the noise (``contrast``: the detector's confidence,
  ``1 - threshold / RMS in slip``), and the pad neither sticks never nor always.

:func:`groan_probability` turns these into one number in [0, 1]: a logistic model over
a few physical terms of them (:func:`terms`), its weights :data:`CALIBRATION` fitted by
``benchmarks/fit_confidence.py`` on the tuning half of the test bench's matrix (seed 16)
and checked on a held-out half (another seed); two cases are decided without it,
because they are not stick-slip by definition: fewer than :data:`MIN_BREAKAWAYS`
breakaways, and a pad that never or always sticks (stick fraction outside
:data:`STICK_FRACTION_RANGE`).
For a friction force alone (:func:`force_probability`) the signature is the sawtooth:
slow loading, sudden drop (a friction damper's force rises and falls alike, both at
the reversals of its motion).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from groanlab.signal.groan import BURST_GAP
from groanlab.signal.phases import StickPhases

#: Fewest breakaways of stick-slip (two full cycles).
MIN_BREAKAWAYS = 3

#: Stick fraction of stick-slip: clear of "never" and "always" sticking. Below 3 % a
#: quiet run is as short as the turning point of an oscillation (a sweep's acceleration
#: passing zero slowly), above 99 % no slip stands above the noise.
STICK_FRACTION_RANGE = (0.03, 0.99)

#: Worst value of each term, for a criterion that could not be measured (NaN).
WORST = {"unidirectional": 0.0, "direction": 0.0, "closure": 0.0, "interval_cv": 2.0,
         "contrast": 0.0}

#: Weights of :func:`groan_probability`: ``bias + sum(weight * term)`` is the log-odds
#: of stick-slip, terms as :func:`terms`. Fitted by ``benchmarks/fit_confidence.py``
#: (L2-regularised logistic regression, each weight of its physical sign; a term the
#: fit holds at 0 adds nothing beyond the others) on the seed-16 matrix of
#: ``benchmarks/make_matrix.py``; docs/analysis.md gives its scores on that matrix and
#: on a held-out one (seed 1717).
CALIBRATION = {
    "bias": -13.44,
    "log_cycles": 1.419,
    "unidirectional": 0.261,
    "direction": 1.57,
    "closure": 1.685,
    "contrast": 0.213,
    "interval_cv": -0.33,
    "stick_margin": 0.0,
}

#: Logistic factors (centre, width) of the force route; the factor is
#: ``1 / (1 + exp(-(value - centre) / width))``.
#: Force route: criterion -> (centre, width). Every drop already
#: exceeds ``threshold_sigma`` noise sigmas, and stick-slip of a soft drive is irregular
#: (Colas et al. 2019), so neither a high contrast nor regular intervals are asked for.
FORCE_FACTORS = {
    "n_cycles": (5.5, 1.0),
    "asymmetry": (0.5, 0.08),  # log10 of rise time over fall time: 3x
    "contrast": (0.05, 0.015),
}


@dataclass(frozen=True)
class Evidence:
    """What speaks for stick-slip in a set of stick phases (see the module docstring)."""

    n_cycles: int
    unidirectional: float
    direction: float
    closure: float
    interval_cv: float
    contrast: float
    stick_fraction: float

    def to_dict(self) -> dict:
        """JSON-ready dict of the criteria."""
        return asdict(self)


def _logistic(value: float, centre: float, width: float) -> float:
    if not np.isfinite(value):
        return 0.0
    return float(1.0 / (1.0 + np.exp(-(value - centre) / width)))


def within_burst_cv(breakaways: np.ndarray) -> float:
    """Robust coefficient of variation (1.4826 MAD over the median) of the breakaway
    intervals inside bursts: a missed breakaway (an interval of two) hardly moves it, an
    irregular process does (NaN below 3 intervals)."""
    gaps = np.diff(np.asarray(breakaways, dtype=np.float64))
    if gaps.size < 3:
        return float("nan")
    inner = gaps[gaps <= BURST_GAP * float(np.median(gaps))]
    if inner.size < 3:
        return float("nan")
    centre = float(np.median(inner))
    return float(1.4826 * np.median(np.abs(inner - centre)) / centre)


def slip_lobes(stick: StickPhases) -> tuple[float, float, float]:
    """``(unidirectional, direction, closure)`` of the relative velocity over the slips.

    ``closure`` is the median over the slips of ``1 - |Δv| / max |v|`` with ``v`` the
    integral of the relative acceleration from the slip's start: 1 when the slip ends
    at the velocity it started from (stick again), 0.5 for the ringing after a knock,
    whose velocity keeps an offset.
    """
    nan = float("nan")
    if stick.rel_vel is None or len(stick.intervals) < 2:
        return nan, nan, nan
    idx = np.round((stick.intervals - stick.t0) * stick.fs).astype(np.int64)
    shares, signs, closures = [], [], []
    for end, start in zip(idx[:-1, 1], idx[1:, 0], strict=True):
        v = stick.rel_vel[end:start]
        total = float(np.sum(np.abs(v)))
        if v.size >= 2 and total > 0:
            shares.append(abs(float(np.sum(v))) / total)
            signs.append(np.sign(np.sum(v)))
        if stick.rel_acc is not None and start - end >= 2:
            u = np.cumsum(stick.rel_acc[end:start])
            peak = float(np.max(np.abs(u)))
            if peak > 0:
                closures.append(1.0 - abs(float(u[-1])) / peak)
    if not shares:
        return nan, nan, nan
    closure = float(np.median(closures)) if closures else 1.0
    return float(np.median(shares)), float(abs(np.mean(signs))), closure


def evidence(stick: StickPhases) -> Evidence:
    """The criteria of stick-slip measured on ``stick`` (a pad/disc detection), on the
    edges its detection decided the phases with (:meth:`~groanlab.signal.phases.
    StickPhases.decision`)."""
    stick = stick.decision()
    unidirectional, direction, closure = slip_lobes(stick)
    return Evidence(n_cycles=int(stick.breakaways.size), unidirectional=unidirectional,
                    direction=direction, closure=closure,
                    interval_cv=within_burst_cv(stick.breakaways),
                    contrast=float(stick.confidence), stick_fraction=stick.stick_fraction)


def _logit(share: float) -> float:
    """Log-odds of a share in [0, 1], clipped to [0.01, 0.99] (about -4.6 .. 4.6)."""
    x = min(max(share, 0.01), 0.99)
    return float(np.log(x / (1.0 - x)))


def terms(ev: Evidence) -> dict[str, float]:
    """The terms of :func:`groan_probability` (:data:`WORST` for a criterion not measured):
    ``log_cycles`` (natural log of the breakaways); the log-odds of the shares
    ``unidirectional``, ``direction`` and ``closure`` (they crowd near 1 for stick-slip,
    where 0.9 and 0.99 differ most); ``contrast`` (0..1); ``interval_cv`` (at most 2);
    ``stick_margin``, the stick fraction's distance from 0 or 1, whichever is nearer."""
    def clean(name: str, value: float) -> float:
        return float(value) if np.isfinite(value) else WORST[name]
    out = {"log_cycles": float(np.log(max(ev.n_cycles, 1)))}
    for name in ("unidirectional", "direction", "closure"):
        out[name] = _logit(clean(name, getattr(ev, name)))
    out["contrast"] = clean("contrast", ev.contrast)
    out["interval_cv"] = min(clean("interval_cv", ev.interval_cv), WORST["interval_cv"])
    sf = ev.stick_fraction if np.isfinite(ev.stick_fraction) else 0.0
    out["stick_margin"] = float(min(sf, 1.0 - sf))
    return out


def log_odds(values: dict[str, float], weights: dict[str, float]) -> float:
    """``bias + sum(weight * term)``: the log-odds of the logistic model."""
    return float(weights["bias"] + sum(weights[k] * v for k, v in values.items()))


def not_stick_slip(ev: Evidence) -> bool:
    """True where stick-slip is excluded by definition: fewer than :data:`MIN_BREAKAWAYS`
    breakaways, or a stick fraction outside :data:`STICK_FRACTION_RANGE`."""
    lo, hi = STICK_FRACTION_RANGE
    return bool(ev.n_cycles < MIN_BREAKAWAYS or not lo < ev.stick_fraction < hi)


def groan_probability(ev: Evidence, weights: dict[str, float] | None = None) -> float:
    """Probability (0..1) that the stick phases behind ``ev`` are stick-slip.

    Zero below :data:`MIN_BREAKAWAYS` breakaways or with a stick fraction outside
    :data:`STICK_FRACTION_RANGE`; else the logistic model of :data:`CALIBRATION` (or
    ``weights``) over :func:`terms`.
    """
    if not_stick_slip(ev):
        return 0.0
    z = log_odds(terms(ev), CALIBRATION if weights is None else weights)
    return float(1.0 / (1.0 + np.exp(-np.clip(z, -50.0, 50.0))))


def _crossing(x: np.ndarray, level: float, rising: bool) -> int:
    """First index where ``x`` crosses ``level`` (up if ``rising``), else its length."""
    hit = np.flatnonzero(x >= level) if rising else np.flatnonzero(x <= level)
    return int(hit[0]) if hit.size else x.size


def force_evidence(force: np.ndarray, fs: float, t0: float, peaks: np.ndarray,
                   troughs: np.ndarray, confidence: float) -> dict:
    """The sawtooth criteria of force drops at ``peaks`` .. ``troughs`` (s): ``n_cycles``,
    ``asymmetry`` (median 10-90 % rise time of the loading over the median 90-10 % fall
    time of the drop) and ``contrast``."""
    x = np.asarray(force, dtype=np.float64)
    p = np.round((np.asarray(peaks) - t0) * fs).astype(np.int64)
    q = np.round((np.asarray(troughs) - t0) * fs).astype(np.int64)
    rises, falls = [], []
    for i in range(1, p.size):
        lo, hi = float(x[q[i - 1]]), float(x[p[i]])
        span = hi - lo
        if span <= 0 or q[i] <= p[i] or p[i] <= q[i - 1]:
            continue
        up = x[q[i - 1]:p[i] + 1]
        rises.append(_crossing(up, lo + 0.9 * span, True) - _crossing(up, lo + 0.1 * span, True))
        down = x[p[i]:q[i] + 1]
        bottom = float(x[q[i]])
        drop = hi - bottom
        falls.append(_crossing(down, bottom + 0.1 * drop, False)
                     - _crossing(down, bottom + 0.9 * drop, False))
    asymmetry = float("nan")
    if rises and falls:
        asymmetry = float(max(np.median(rises), 0.5) / max(np.median(falls), 0.5))
    return {"n_cycles": int(p.size), "asymmetry": asymmetry, "contrast": float(confidence)}


def force_probability(ev: dict) -> float:
    """Probability (0..1) that force drops with the criteria ``ev`` are stick-slip: enough
    cycles, each loading much slower than the drop that ends it (a sawtooth)."""
    values = {**ev, "asymmetry": np.log10(ev["asymmetry"]) if ev["asymmetry"] > 0
              else float("nan")}
    p = 1.0
    for name, (centre, width) in FORCE_FACTORS.items():
        p *= _logistic(float(values[name]), centre, width)
    return float(p)
