"""Fit metrics: how far a simulated recording is from a measured one.

Pure functions on numbers and arrays, plus :data:`METRICS`, the one table of metric
names, units, default tolerances and pass rules that the spec, the verdict, the JSON
and the docs (``docs/validation-spec.md``) all use.

Formulas (``m`` = model, ``r`` = recording/measurement):

============================  =========================================================
metric                        formula
============================  =========================================================
relative error                ``|m - r| / |r|`` (0 when both are 0, inf when only r is)
difference                    ``m - r``
RMS ratio                     ``sqrt(mean(x_m²)) / sqrt(mean(x_r²))``
log-spectral distance (dB)    ``sqrt(mean_k (10 log10(S_m(f_k) / S_r(f_k)))²)`` over the
                              band's PSD bins ``f_lo <= f_k <= f_hi``
                              (:func:`log_spectral_distance`); validation takes it over
                              third-octave band levels instead of bins
                              (``compare.band_level_distance``)
limit-cycle shape distance    ``sqrt(mean_j (ĉ_m(φ_j) - ĉ_r(φ_j))²)``, ĉ the cycle of
                              ``rel_vel`` averaged over cycles at phase φ_j ∈ [0, 1)
                              (breakaway to breakaway), standardised to zero mean and
                              unit standard deviation; 0 = same shape, 2 = inverted
aligned NRMSE                 ``min over lag of sqrt(mean((x_m(t+lag) - x_r(t))²)) /
                              sqrt(mean(x_r²))`` over a short window, the lag found by
                              cross-correlation
============================  =========================================================

The uncertainty of a metric is its standard error over segments of the recording:
``std(values, ddof=1) / sqrt(K)`` for the metric evaluated on K segment pairs; the
stick metrics add the stick detector's own (:mod:`groanlab.validate.detection`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal as sps

from groanlab.errors import GroanlabError


@dataclass(frozen=True)
class MetricDef:
    """What a metric means and how it passes.

    Parameters
    ----------
    description : str
        One line for reports.
    unit : str
        Unit of the value (``"1"`` for dimensionless).
    tolerance : float
        Default tolerance.
    rule : {"abs", "ratio"}
        ``"abs"``: pass iff ``|value| <= tolerance``; ``"ratio"``: pass iff
        ``|value - 1| <= tolerance``.
    """

    description: str
    unit: str
    tolerance: float
    rule: str = "abs"


#: Metric name -> definition. The one list of metrics (spec keys, JSON keys, docs).
METRICS: dict[str, MetricDef] = {
    "stick_slip_frequency_error": MetricDef(
        "relative error of the stick-slip frequency (breakaways per second)", "1", 0.05),
    "groan_frequency_error": MetricDef(
        "relative error of the groan frequency (pad-acceleration PSD peak in the groan band)",
        "1", 0.05),
    "stick_fraction_difference": MetricDef(
        "model minus measured fraction of time in stick", "1", 0.05),
    "mean_stick_error": MetricDef("relative error of the mean stick duration", "1", 0.15),
    "mean_slip_error": MetricDef("relative error of the mean slip duration", "1", 0.15),
    "rms_ratio_pad_accel": MetricDef(
        "RMS of model over measured pad acceleration (analysed, high-passed)", "1", 0.3,
        "ratio"),
    "rms_ratio_disc_accel": MetricDef(
        "RMS of model over measured disc acceleration (analysed, high-passed)", "1", 0.3,
        "ratio"),
    "psd_log_spectral_distance": MetricDef(
        "RMS dB difference of the pad-acceleration third-octave band levels (bands above "
        "the noise floor, hum left out)", "dB", 6.0),
    "r200_difference": MetricDef(
        "model minus measured band-power ratio r200 (Seemann-Hetzler eq. 10)", "1", 0.05),
    "spectral_centroid_error": MetricDef(
        "relative error of the spectral centre of gravity", "1", 0.1),
    "limit_cycle_distance": MetricDef(
        "RMS distance of the standardised mean rel_vel cycles", "1", 0.35),
    "nrmse_aligned": MetricDef(
        "NRMSE of pad acceleration after alignment by cross-correlation", "1", 0.6),
}


#: Coverage factor of the decision: a metric is decided beyond ``COVERAGE`` uncertainties.
COVERAGE = 2.0
#: The three outcomes of a metric and of a verdict.
STATUSES: tuple[str, ...] = ("pass", "fail", "undecided")


def deviation(name: str, value: float) -> float:
    """How far ``value`` of metric ``name`` is from perfect: ``|v|``, or ``|v - 1|`` for
    ratio metrics (NaN when the value is missing)."""
    if value is None or math.isnan(value):
        return math.nan
    return abs(value - 1.0) if METRICS[name].rule == "ratio" else abs(value)


def passes(name: str, value: float, tolerance: float) -> bool:
    """Whether ``value`` of metric ``name`` is within ``tolerance`` (NaN never passes)."""
    d = deviation(name, value)
    return math.isfinite(d) and d <= tolerance


def status(name: str, value: float, uncertainty: float, tolerance: float) -> str:
    """``"pass"``, ``"fail"`` or ``"undecided"`` for one metric, given its uncertainty.

    With the deviation ``d`` (:func:`deviation`) and the 1-sigma uncertainty ``u``: pass
    if ``d + 2u <= tol``, fail if ``d - 2u > tol``, undecided between. A missing or
    infinite value fails; a missing uncertainty (one segment) counts as 0, an infinite
    one leaves a finite value undecided.
    """
    d = deviation(name, value)
    if not math.isfinite(d):
        return "fail"
    u = 0.0 if uncertainty is None or math.isnan(uncertainty) else abs(uncertainty)
    if d + COVERAGE * u <= tolerance:
        return "pass"
    if d - COVERAGE * u > tolerance:
        return "fail"
    return "undecided"


def combined_status(statuses: Sequence[str]) -> str:
    """The verdict of several outcomes: fail if any fails, else undecided if any is,
    else pass (also for none)."""
    for outcome in ("fail", "undecided"):
        if outcome in statuses:
            return outcome
    return "pass"


def relative_error(model: float, measured: float) -> float:
    """``|model - measured| / |measured|``; 0 if both are 0, inf if only ``measured`` is."""
    if not (math.isfinite(model) and math.isfinite(measured)):
        return math.nan
    if measured == 0:
        return 0.0 if model == 0 else math.inf
    return abs(model - measured) / abs(measured)


def difference(model: float, measured: float) -> float:
    """``model - measured`` (NaN if either is not finite)."""
    if not (math.isfinite(model) and math.isfinite(measured)):
        return math.nan
    return float(model - measured)


def rms(x: np.ndarray) -> float:
    """Root mean square of ``x``."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        raise GroanlabError("RMS of an empty signal")
    return float(np.sqrt(np.mean(x * x)))


def rms_ratio(x_model: np.ndarray, x_measured: np.ndarray) -> float:
    """``rms(x_model) / rms(x_measured)`` (inf if the measurement is all zero)."""
    ref = rms(x_measured)
    value = rms(x_model)
    if ref == 0:
        return 1.0 if value == 0 else math.inf
    return value / ref


def log_spectral_distance(f: np.ndarray, s_model: np.ndarray, s_measured: np.ndarray, *,
                          band: tuple[float, float]) -> float:
    """RMS difference in dB of two PSDs on the same frequency grid, over ``band`` (Hz).

    Parameters
    ----------
    f : ndarray
        Frequencies (Hz) of both PSDs.
    s_model, s_measured : ndarray
        PSDs (any unit²/Hz, the same for both).
    band : (float, float)
        ``(f_lo, f_hi)`` in Hz, both ends included.
    """
    f = np.asarray(f, dtype=float)
    lo, hi = band
    sel = (f >= lo) & (f <= hi)
    if not np.any(sel):
        raise GroanlabError(f"PSD band {lo:g}-{hi:g} Hz contains no frequency bin")
    tiny = np.finfo(float).tiny
    a = np.maximum(np.asarray(s_model, dtype=float)[sel], tiny)
    b = np.maximum(np.asarray(s_measured, dtype=float)[sel], tiny)
    return float(np.sqrt(np.mean((10.0 * np.log10(a / b)) ** 2)))


def mean_cycle(x: np.ndarray, starts: Sequence[int] | np.ndarray, *,
               n_phase: int = 64) -> np.ndarray:
    """The average period-normalised cycle of ``x``.

    Parameters
    ----------
    x : ndarray
        Signal (e.g. relative velocity).
    starts : sequence of int
        Sample indices where cycles begin (e.g. breakaways); consecutive pairs bound one
        cycle.
    n_phase : int
        Number of phase points in [0, 1).

    Returns
    -------
    ndarray
        ``n_phase`` values: the mean over cycles of ``x`` interpolated at phases j/n_phase.
        NaN-filled when fewer than one complete cycle is given.
    """
    x = np.asarray(x, dtype=float)
    starts = np.asarray(starts, dtype=int)
    phase = np.arange(n_phase) / n_phase
    cycles = []
    for a, b in itertools.pairwise(starts):
        if b - a < 2 or a < 0 or b >= x.size:
            continue
        idx = a + phase * (b - a)
        cycles.append(np.interp(idx, np.arange(a, b + 1), x[a:b + 1]))
    if not cycles:
        return np.full(n_phase, np.nan)
    return np.mean(cycles, axis=0)


def standardise(c: np.ndarray) -> np.ndarray:
    """``(c - mean c) / std c`` (zeros for a constant ``c``)."""
    c = np.asarray(c, dtype=float)
    sd = np.std(c)
    return np.zeros_like(c) if sd == 0 else (c - np.mean(c)) / sd


def cycle_shape_distance(c_model: np.ndarray, c_measured: np.ndarray) -> float:
    """RMS distance of two standardised mean cycles (0 same shape, 2 inverted)."""
    a, b = np.asarray(c_model, dtype=float), np.asarray(c_measured, dtype=float)
    if a.shape != b.shape:
        raise GroanlabError(f"cycles of different lengths {a.size} and {b.size}")
    if np.isnan(a).any() or np.isnan(b).any():
        return math.nan
    return float(np.sqrt(np.mean((standardise(a) - standardise(b)) ** 2)))


def best_lag(reference: np.ndarray, signal: np.ndarray, *, max_lag: int) -> int:
    """Lag (samples) of ``signal`` that best matches ``reference`` by cross-correlation.

    ``signal[lag : lag + len(reference)]`` lines up with ``reference``; lags run from 0
    to ``min(max_lag, len(signal) - len(reference))``. The score is the normalised
    (Pearson) correlation of ``reference`` with each piece of ``signal``, computed with
    FFTs and running sums.
    """
    ref = np.asarray(reference, dtype=float)
    sig = np.asarray(signal, dtype=float)
    n = ref.size
    top = min(max_lag, sig.size - n)
    if top < 0:
        raise GroanlabError(f"alignment: model signal ({sig.size}) shorter than window ({n})")
    piece = sig[: top + n]
    ref0 = ref - ref.mean()
    numerator = sps.correlate(piece, ref0, mode="valid", method="fft")
    c1 = np.concatenate(([0.0], np.cumsum(piece)))
    c2 = np.concatenate(([0.0], np.cumsum(piece * piece)))
    sums, squares = c1[n:] - c1[:-n], c2[n:] - c2[:-n]
    spread = np.sqrt(np.clip(squares - sums * sums / n, 0.0, None))
    norms = spread * np.linalg.norm(ref0)
    ok = norms > 1e-12 * max(float(norms.max()), 1e-300)
    corr = np.divide(numerator, norms, out=np.full(top + 1, -np.inf), where=ok)
    return int(np.argmax(corr))


def aligned_nrmse(x_model: np.ndarray, x_measured: np.ndarray, *, max_lag: int) -> float:
    """NRMSE of ``x_measured`` against the best-aligned piece of ``x_model``.

    Parameters
    ----------
    x_model : ndarray
        Model signal, at least ``len(x_measured)`` samples (extra samples give room to
        shift).
    x_measured : ndarray
        The measured window.
    max_lag : int
        Largest shift (samples) tried; one stick-slip period or more.

    Returns
    -------
    float
        ``rms(x_model[lag:lag+n] - x_measured) / rms(x_measured)`` at the lag of maximum
        normalised cross-correlation.
    """
    ref = np.asarray(x_measured, dtype=float)
    lag = best_lag(ref, x_model, max_lag=max_lag)
    piece = np.asarray(x_model, dtype=float)[lag: lag + ref.size]
    scale = rms(ref)
    return math.inf if scale == 0 else rms(piece - ref) / scale


def standard_error(values: Sequence[float]) -> float:
    """``std(values, ddof=1) / sqrt(K)`` over the finite values (NaN if fewer than 2)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size < 2:
        return math.nan
    return float(np.std(v, ddof=1) / np.sqrt(v.size))


def segment_bounds(t_start: float, t_end: float, n_segments: int) -> list[tuple[float, float]]:
    """``n_segments`` equal, adjacent time windows covering ``t_start..t_end`` (s)."""
    if n_segments < 1:
        raise GroanlabError(f"number of segments must be >= 1, got {n_segments}")
    edges = np.linspace(t_start, t_end, n_segments + 1)
    return [(float(a), float(b)) for a, b in itertools.pairwise(edges)]
