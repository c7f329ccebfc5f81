"""Validate a model against a recording: run it alongside, analyse both alike, score, judge.

:func:`validate_model` is the whole job behind ``groanlab validate``:

1. read the recording through the spec's channel mapping and window
   (:func:`~groanlab.validate.alongside.measurement`);
2. build the model with the recording's operating conditions and simulate it at the
   recording's rate over its window, as its accelerometers would record it
   (:func:`~groanlab.validate.alongside.simulate_alongside`);
3. analyse both with :func:`groanlab.analysis.analyze` — one code path, the same
   settings;
4. compute every metric of :data:`~groanlab.validate.metrics.METRICS` on the whole
   window, and again on ``segments`` equal segment pairs for its uncertainty (the
   standard error over segments; the stick metrics add the stick detector's own,
   :mod:`~groanlab.validate.detection`);
5. judge each metric against its tolerance and uncertainty
   (:func:`~groanlab.validate.metrics.status`): pass, fail or undecided; the verdict
   fails if any metric fails, else is undecided if any is, else passes.

The result's :meth:`Validation.to_dict` is the JSON of ``groanlab validate --json``
(schema in ``docs/validation-spec.md``).
"""

from __future__ import annotations

import itertools
import math
import platform
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy

from groanlab import __version__
from groanlab.analysis import DEFAULT_HIGHPASS_HZ, analyze
from groanlab.errors import GroanlabError
from groanlab.models.lumped import Model
from groanlab.recording import Recording
from groanlab.signal.conditioning import noise_gain
from groanlab.signal.filters import integrate_twice
from groanlab.signal.hum import line_mask
from groanlab.signal.intervals import white_noise_sigma
from groanlab.signal.octave import band_edges, band_powers
from groanlab.signal.phases import StickPhases
from groanlab.signal.spectral import band_power_ratio, welch_psd
from groanlab.signal.stickslip import detected_with
from groanlab.validate import metrics as mx
from groanlab.validate.alongside import (
    build_model,
    measurement,
    operating_conditions,
    simulate_alongside,
)
from groanlab.validate.conditioning import (
    GROAN_BAND_HZ,
    Conditioning,
    compared_hum,
    condition,
    detected_as,
    find_conditioning,
    given_detection,
    without_motion_lines,
)
from groanlab.validate.detection import (
    DETECTED,
    detection_uncertainty,
    lagged_edges,
    segment_values,
    undetected_reason,
)
from groanlab.validate.observe import Observation, observe
from groanlab.validate.sensor import SENSOR_ROLES
from groanlab.validate.spec import ValidationSpec, load_spec

#: Welch segments the PSD comparison averages at least (50 % overlap: about twice as many).
PSD_MIN_SEGMENTS = 4
#: A third-octave band counts in the PSD distance when the measurement stands this far
#: (dB) above its estimated white-noise floor there.
FLOOR_MARGIN_DB = 6.0
#: Cycles of the stick-slip motion in one NRMSE alignment window.
NRMSE_WINDOW_CYCLES = 3
#: Phase points of the averaged limit cycle.
CYCLE_PHASES = 64


@dataclass(frozen=True)
class Validation:
    """The outcome of :func:`validate_model`: the dict plus the objects behind it (for plots).

    Attributes
    ----------
    result : dict
        The JSON document (``verdict``, ``metrics``, ``model``, ``recording`` ...).
    measured, simulated : Recording
        The calibrated, windowed measurement and the simulated sensor view.
    analyses : dict
        ``{"measured": Analysis, "simulated": Analysis}``.
    """

    result: dict[str, Any]
    measured: Recording
    simulated: Recording
    analyses: dict[str, Any]

    @property
    def passed(self) -> bool:
        """True when the verdict is ``"pass"``."""
        return self.result["verdict"] == "pass"

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready result."""
        return self.result

    def _rows(self) -> list[tuple[str, ...]]:
        def fmt(value: Any) -> str:
            return f"{value:.4g}" if isinstance(value, float) else str(value)

        return [(name, row["status"], fmt(row.get("value")), fmt(row.get("tolerance")),
                 fmt(row.get("uncertainty")), row.get("unit") or "-")
                for name, row in self.result["metrics"].items()]

    def _title(self) -> str:
        statuses = [row["status"] for row in self.result["metrics"].values()]
        model = self.result.get("model") or {}
        return (f"Validation {self.result['verdict'].upper()} ({statuses.count('pass')} "
                f"passed / {statuses.count('fail')} failed / {statuses.count('undecided')} "
                f"undecided): model {model.get('name', '-')} ({model.get('friction', '-')}) "
                f"against {self.result.get('recording', {}).get('path', '-')}")

    def __repr__(self) -> str:
        rows = self._rows()
        lines = [self._title()]
        lines += [f"  {name:<28} {status:<9} {value} (tol {tol}, u {u}) [{unit}]"
                  for name, status, value, tol, u, unit in rows[:20]]
        if len(rows) > 20:
            lines.append(f"  ... {len(rows) - 20} more metrics")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        from groanlab.recording import html_table

        return html_table(self._title(), ("metric", "result", "value", "tolerance",
                                          "uncertainty", "unit"), self._rows())


def analysis_options(spec: ValidationSpec) -> dict[str, Any]:
    """Keyword options of :func:`groanlab.analysis.analyze` from the spec."""
    options = dict(spec.analysis_options)
    if spec.highpass_hz is not None:
        options["highpass_hz"] = spec.highpass_hz
    return options


def analyse(rec: Recording, spec: ValidationSpec, *, t_from: float | None = None,
            t_to: float | None = None, lowpass_hz: float | None = None) -> Observation:
    """Analyse ``rec`` (measured or simulated alike, as recorded) and extract what the
    metrics need (accelerations without the hum lines ``rec`` is marked with,
    :func:`~groanlab.validate.conditioning.condition`, band-limited at ``lowpass_hz``)."""
    roles = rec.roles
    with detected_with(given_detection(rec, rec.by_role("pad_accel").rate)):
        analysis = analyze(rec, pad=roles["pad_accel"], disc=roles.get("disc_accel"),
                           t_from=t_from, t_to=t_to, **analysis_options(spec))
    obs = observe(analysis, rec.window(t_from, t_to), lowpass_hz=lowpass_hz,
                  hum_hz=compared_hum(rec))
    obs.features.update(band_features(obs, lowpass_hz))
    return obs


def band_features(obs: Observation, top_hz: float | None) -> dict[str, float]:
    """Spectral features of the compared (hum-free, band-limited) pad acceleration:
    ``groan_frequency_hz`` (the PSD's peak within ``GROAN_BAND_HZ`` below ``top_hz``;
    kept when the analysis reports it), ``groan_lines_hz`` (:func:`groan_lines`),
    ``band_centroid_hz`` (its centre of gravity there) and ``r200`` (Seemann-Hetzler
    eq. 10 of its double integral, with the analysis' high-pass, order, segment and
    band)."""
    pad = obs.accel["pad_accel"]
    f, S = welch_psd(pad, obs.fs, nperseg=_psd_segment(obs.fs, pad.size))
    hi = GROAN_BAND_HZ[1] if top_hz is None else min(GROAN_BAND_HZ[1], top_hz)
    inside = (f >= max(GROAN_BAND_HZ[0], obs.highpass_hz)) & (f <= hi)
    out: dict[str, Any] = {"groan_frequency_hz": math.nan, "band_centroid_hz": math.nan,
                           "groan_lines_hz": []}
    if inside.any() and np.sum(S[inside]) > 0:
        f_in, s_in = f[inside], S[inside]
        out = {"groan_frequency_hz": float(f_in[np.argmax(s_in)]),
               "band_centroid_hz": float(np.sum(f_in * s_in) / np.sum(s_in)),
               "groan_lines_hz": groan_lines(f_in, s_in)}
    if "groan_frequency_hz" in obs.features:
        del out["groan_frequency_hz"]
    out["r200"] = r200(displacement(obs), obs)
    return out


def displacement(obs: Observation) -> np.ndarray:
    """The compared pad acceleration integrated twice (m), with the analysis' high-pass
    and order."""
    return integrate_twice(obs.accel["pad_accel"], obs.fs, highpass_hz=obs.highpass_hz,
                           order=obs.analysis.settings["order"])


def r200(disp: np.ndarray, obs: Observation) -> float:
    """Seemann-Hetzler's r200 (eq. 10) of the displacement ``disp``: its power below the
    analysis' ``band_hz`` over its whole power, from a Welch PSD of the analysis' segment
    (at most ``disp``'s length)."""
    nperseg = obs.analysis.settings["nperseg"]
    nperseg = None if nperseg is None else min(int(nperseg), disp.size)
    return band_power_ratio(*welch_psd(disp, obs.fs, nperseg=nperseg),
                            f_band=obs.analysis.settings["band_hz"])


#: r200's pieces span at least this many periods of the analysis high-pass. The
#: displacement's power lies at its lowest frequencies (the acceleration's spectrum over
#: (2 pi f)^4), down to the high-pass, and a piece shorter than its period does not
#: resolve them: its r200 is that of its few lowest bins.
R200_PIECE_PERIODS = 1.0


def r200_pieces(n: int, fs: float, highpass_hz: float, segments: int) -> int:
    """How many pieces r200's uncertainty is taken over in a window of ``n`` samples:
    ``segments``, fewer when they would be shorter than :data:`R200_PIECE_PERIODS`
    periods of ``highpass_hz``; 0 when r200 cannot be judged (the window holds no
    such piece, or one only while ``segments`` asks for an uncertainty)."""
    fit = int(n * highpass_hz / (R200_PIECE_PERIODS * fs))
    if fit < 1 or (segments >= 2 and fit < 2):
        return 0
    return min(segments, fit)


def not_applicable(meas: Observation, spec: ValidationSpec) -> dict[str, str]:
    """Metric -> why this measurement cannot give it (left out of the table and the
    verdict, listed in the result's ``not_applicable``)."""
    n = meas.accel["pad_accel"].size
    if r200_pieces(n, meas.fs, meas.highpass_hz, spec.segments):
        return {}
    piece = R200_PIECE_PERIODS / meas.highpass_hz
    need = piece * (2 if spec.segments >= 2 else 1)
    return {"r200_difference": (
        f"the window ({n / meas.fs:.3g} s) is shorter than {need:.3g} s: r200 needs pieces "
        f"of {piece:.3g} s, {R200_PIECE_PERIODS:g} period of the {meas.highpass_hz:g} Hz "
        "high-pass, to resolve the displacement's low frequencies"
        + (", and two of them for its uncertainty" if spec.segments >= 2 else ""))}


def r200_spread(meas: Observation, sim: Observation, pieces: int) -> float:
    """Standard error of ``r200_model - r200_measured`` over ``pieces`` equal pieces of
    the whole window's displacements (NaN with fewer than 2)."""
    if pieces < 2:
        return math.nan
    d_m, d_s = displacement(meas), displacement(sim)
    n = min(d_m.size, d_s.size)
    return mx.standard_error([r200(b, sim) - r200(a, meas) for a, b in
                              zip(np.array_split(d_m[:n], pieces),
                                  np.array_split(d_s[:n], pieces), strict=True)])


#: Lines of the pad-acceleration PSD this close (dB) to its peak are groan frequencies
#: as much as the peak: a chain's resonance or roll-off tilts the spectrum by as much.
GROAN_TIE_DB = 1.0


def groan_lines(f: np.ndarray, S: np.ndarray) -> list[float]:
    """Frequencies (Hz) of the local maxima of the PSD ``S`` within :data:`GROAN_TIE_DB`
    of its highest, strongest first."""
    inner = np.flatnonzero((S[1:-1] >= S[:-2]) & (S[1:-1] > S[2:])) + 1
    peaks = np.append(inner, np.argmax(S))
    near = np.unique(peaks[S[peaks] >= S.max() * 10 ** (-GROAN_TIE_DB / 10)])
    return [float(f[i]) for i in near[np.argsort(S[near])[::-1]]]


def groan_frequency_pair(measured: Mapping[str, Any], model: Mapping[str, Any]
                         ) -> tuple[float, float]:
    """The (measured, model) groan frequencies (Hz) compared: each side's
    ``groan_frequency_hz`` or one of its ``groan_lines_hz``, the pair closest in relative
    terms (two lines within :data:`GROAN_TIE_DB` make either the groan frequency)."""
    def candidates(features: Mapping[str, Any]) -> list[float]:
        return [_num(features, "groan_frequency_hz"),
                *(float(h) for h in features.get("groan_lines_hz") or ())]

    pairs = [(r, m) for r in candidates(measured) for m in candidates(model)
             if math.isfinite(r) and math.isfinite(m)]
    if not pairs:
        return _num(measured, "groan_frequency_hz"), _num(model, "groan_frequency_hz")
    return min(pairs, key=lambda rm: mx.relative_error(rm[1], rm[0]))


def _psd_segment(fs: float, n: int) -> int:
    """Welch segment of the spectral metrics: about 1 Hz bins, at least PSD_MIN_SEGMENTS."""
    return min(2 ** int(np.ceil(np.log2(fs))), 2 ** int(np.log2(max(n // PSD_MIN_SEGMENTS, 8))))


#: Metrics that are the relative error of an analysis feature: name -> feature.
RELATIVE_METRICS: dict[str, str] = {
    "stick_slip_frequency_error": "stick_slip_frequency_hz",
    "groan_frequency_error": "groan_frequency_hz",
    "mean_stick_error": "mean_stick_s", "mean_slip_error": "mean_slip_s",
    "spectral_centroid_error": "band_centroid_hz"}
#: Metrics that are the difference model - measured of a feature: name -> feature.
DIFFERENCE_METRICS: dict[str, str] = {"stick_fraction_difference": "stick_fraction",
                                      "r200_difference": "r200"}


def signed_deviation(name: str, value: float, measured: float, model: float) -> float:
    """The deviation of a metric with its sign: ``(m - r) / |r|`` for a relative error,
    ``value - 1`` for a ratio, else the value (smooth through the optimum, for fits)."""
    if name in RELATIVE_METRICS and math.isfinite(value) and measured != 0 \
            and math.isfinite(measured) and math.isfinite(model):
        return (model - measured) / abs(measured)
    return value - 1.0 if mx.METRICS[name].rule == "ratio" else value


def psd_band(spec: ValidationSpec, conditioning: Conditioning) -> tuple[float, float]:
    """The PSD comparison band (Hz): the spec's ``band_hz``, else the spectral band."""
    setting = spec.metrics.get("psd_log_spectral_distance")
    if setting is not None and setting.band_hz is not None:
        return setting.band_hz
    return conditioning.band_hz


def band_level_distance(meas: Observation, sim: Observation, *, band: tuple[float, float],
                        conditioning: Conditioning) -> float:
    """RMS dB difference of the third-octave band levels of the pad accelerations.

    Over the IEC 61260 third-octave bands with mid-band frequencies in ``band``, the
    hum lines' bins left out, and only the bands where the measurement stands
    :data:`FLOOR_MARGIN_DB` above its white-noise floor (NaN when none does).
    """
    pad_m, pad_s = meas.accel["pad_accel"], sim.accel["pad_accel"]
    nperseg = _psd_segment(meas.fs, min(pad_m.size, pad_s.size))
    f, s_m = welch_psd(pad_m, meas.fs, nperseg=nperseg)
    _, s_s = welch_psd(pad_s, sim.fs, nperseg=nperseg)
    _, lower, upper = band_edges(*band)
    keep = line_mask(f, conditioning.hum_hz)
    p_m = band_powers(f, s_m, lower, upper, keep=keep)
    p_s = band_powers(f, s_s, lower, upper, keep=keep)
    floor = conditioning.noise_density.get("pad_accel", 0.0) * (upper - lower)
    use = np.isfinite(p_m) & (p_m >= floor * 10 ** (FLOOR_MARGIN_DB / 10)) & (p_m > 0)
    if not use.any():
        return math.nan
    tiny = np.finfo(float).tiny
    ratio_db = 10.0 * np.log10(np.maximum(p_s[use], tiny) / p_m[use])
    return float(np.sqrt(np.mean(ratio_db ** 2)))


def metric_values(meas: Observation, sim: Observation, *, band: tuple[float, float],
                  conditioning: Conditioning) -> dict[str, tuple[float, float, float]]:
    """Every metric for one measured/simulated pair: name -> (value, measured, model).

    ``measured`` and ``model`` are the compared features (NaN where a metric compares
    signals rather than two numbers).
    """
    fm, fs_ = meas.features, sim.features
    nan = math.nan
    out: dict[str, tuple[float, float, float]] = {}
    for name, key in RELATIVE_METRICS.items():
        r, m = (groan_frequency_pair(fm, fs_) if key == "groan_frequency_hz"
                else (_num(fm, key), _num(fs_, key)))
        out[name] = (mx.relative_error(m, r), r, m)
    for name, key in DIFFERENCE_METRICS.items():
        out[name] = (mx.difference(_num(fs_, key), _num(fm, key)), _num(fm, key),
                     _num(fs_, key))
    for role in SENSOR_ROLES:
        if role in meas.accel and role in sim.accel:
            out[f"rms_ratio_{role}"] = (mx.rms_ratio(sim.accel[role], meas.accel[role]),
                                        mx.rms(meas.accel[role]), mx.rms(sim.accel[role]))
    out["psd_log_spectral_distance"] = (
        band_level_distance(meas, sim, band=band, conditioning=conditioning), nan, nan)
    out["limit_cycle_distance"] = (_cycle_distance(meas, sim), nan, nan)
    out["nrmse_aligned"] = (_nrmse(meas, sim), nan, nan)
    return out


def _num(features: Mapping[str, Any], key: str) -> float:
    value = features.get(key)
    return math.nan if value is None else float(value)


def _cycle_distance(meas: Observation, sim: Observation,
                    spans: tuple[tuple[float, float], tuple[float, float]] | None = None
                    ) -> float:
    """``limit_cycle_distance`` of the two sides' mean cycles; with ``spans`` (s, one per
    side) over the cycles starting in them only."""
    velocities = (meas.rel_vel, sim.rel_vel)
    if velocities[0] is None or velocities[1] is None:
        return math.nan
    c_m, c_s = (mx.mean_cycle(vel, _starts_within(obs, span), n_phase=CYCLE_PHASES)
                for vel, obs, span in zip((velocities[0], velocities[1]), (meas, sim),
                                          spans or (None, None), strict=True))
    return mx.cycle_shape_distance(c_s, c_m)


def _starts_within(obs: Observation, span: tuple[float, float] | None) -> np.ndarray:
    """The cycle starts (samples) of the cycles that start within ``span`` (s; all
    without), with the start that ends the last of them."""
    if span is None or obs.analysis.stick is None:
        return obs.cycle_starts
    t = obs.analysis.stick.t0 + obs.cycle_starts / obs.fs
    inside = np.flatnonzero((t >= span[0]) & (t < span[1]))
    return obs.cycle_starts[inside[0]: inside[-1] + 2] if inside.size else inside


def cycle_segment_values(meas: Observation, sim: Observation,
                         bounds: list[tuple[float, float]]) -> list[float]:
    """``limit_cycle_distance`` on each segment pair of the whole window's detections:
    the cycles of each side that start in the segment, the model's segments shifted by
    the motion's lag (:func:`~groanlab.validate.detection.lagged_edges`), as the stick
    metrics' segments (:func:`~groanlab.validate.detection.segment_values`). A segment
    analysed on its own holds few cycles, which its detection may cut or miss."""
    st_m, st_s = meas.analysis.stick, sim.analysis.stick
    if st_m is None or st_s is None or not bounds:
        return []
    edges, lag = lagged_edges(st_m, st_s, bounds)
    return [_cycle_distance(meas, sim, ((a, b), (a + lag, b + lag)))
            for a, b in itertools.pairwise(edges)]


def _nrmse(meas: Observation, sim: Observation) -> float:
    """Aligned NRMSE of a window of NRMSE_WINDOW_CYCLES cycles in the middle."""
    x_m, x_s = meas.accel["pad_accel"], sim.accel["pad_accel"]
    f0 = _num(meas.features, "stick_slip_frequency_hz")
    period = round(meas.fs / f0) if math.isfinite(f0) and f0 > 0 else x_m.size // 8
    width = min(NRMSE_WINDOW_CYCLES * period, x_m.size // 2)
    if width < 8:
        return math.nan
    start = (x_m.size - width) // 2
    return mx.aligned_nrmse(x_s, x_m[start: start + width], max_lag=x_s.size - width)


def score(meas: Observation, sim: Observation, spec: ValidationSpec, *,
          segments: list[tuple[Observation, Observation]],
          conditioning: Conditioning,
          bounds: list[tuple[float, float]] | None = None) -> dict[str, dict[str, Any]]:
    """The ``metrics`` table: value, tolerance, pass, uncertainty, unit, description.

    The uncertainty of a stick metric is taken over the whole window's detections cut
    at the segment ``bounds`` (s; :func:`~groanlab.validate.detection.segment_values`),
    that of ``r200_difference`` over pieces of its own length (:func:`r200_spread`),
    the others' over the analysed ``segments``; metrics :func:`not_applicable` to the
    measurement are left out.
    """
    band = psd_band(spec, conditioning)
    whole = metric_values(meas, sim, band=band, conditioning=conditioning)
    parts = [metric_values(m, s, band=band, conditioning=conditioning) for m, s in segments]
    skipped = not_applicable(meas, spec)
    table: dict[str, dict[str, Any]] = {}
    for name, (value, measured, model) in whole.items():
        setting = spec.metrics.get(name)
        if setting is None or not setting.enabled or name in skipped:
            continue
        definition = mx.METRICS[name]
        u_segments = _segment_uncertainty(name, meas, sim, parts, bounds, spec.segments)
        u_detection = detection_uncertainty(name, meas.analysis.stick, sim.analysis.stick,
                                            ratio=model / measured if measured else math.nan)
        uncertainty = math.hypot(0.0 if math.isnan(u_segments) else u_segments, u_detection)
        if math.isnan(u_segments) and u_detection == 0:
            uncertainty = u_segments
        outcome = mx.status(name, value, uncertainty, setting.tolerance)
        reason = undetected_reason(name, meas)
        if reason:
            outcome = "undecided"
        table[name] = {
            "value": value, "tolerance": setting.tolerance,
            "pass": outcome == "pass", "status": outcome,
            "uncertainty": uncertainty, "uncertainty_detection": u_detection,
            "unit": definition.unit, "rule": definition.rule,
            "description": definition.description,
            "measured": measured, "model": model,
        }
        if reason:
            table[name]["reason"] = reason
    if "psd_log_spectral_distance" in table:
        table["psd_log_spectral_distance"]["band_hz"] = list(band)
    return table


def _segment_uncertainty(name: str, meas: Observation, sim: Observation,
                         parts: list[dict[str, tuple[float, float, float]]],
                         bounds: list[tuple[float, float]] | None, segments: int) -> float:
    """The segment part of metric ``name``'s uncertainty (NaN when unknown)."""
    if name == "r200_difference":
        return r200_spread(meas, sim, r200_pieces(meas.accel["pad_accel"].size, meas.fs,
                                                  meas.highpass_hz, segments))
    if bounds and name in DETECTED:
        return mx.standard_error(segment_values(name, meas.analysis.stick,
                                                sim.analysis.stick, bounds))
    if bounds and name == "limit_cycle_distance":
        return mx.standard_error(cycle_segment_values(meas, sim, bounds))
    return mx.standard_error([p[name][0] for p in parts if name in p])


def software() -> dict[str, str]:
    """Versions of groanlab and the libraries behind the numbers."""
    import numba  # lazy: only for the version string

    return {"groanlab": __version__, "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__}


def _segment_pairs(meas_rec: Recording, sim_rec: Recording, spec: ValidationSpec, *,
                   lowpass_hz: float) -> list[tuple[Observation, Observation]]:
    bounds = mx.segment_bounds(meas_rec.t_start, meas_rec.t_end, spec.segments)
    pairs: list[tuple[Observation, Observation]] = []
    if spec.segments < 2:
        return pairs
    for a, b in bounds:
        try:
            pairs.append((analyse(meas_rec, spec, t_from=a, t_to=b, lowpass_hz=lowpass_hz),
                          analyse(sim_rec, spec, t_from=a, t_to=b, lowpass_hz=lowpass_hz)))
        except GroanlabError:  # a segment too short for the filters: no spread from it
            continue
    return pairs


@dataclass(frozen=True)
class Alongside:
    """How to run the model alongside one recording (picklable, for worker processes).

    Attributes
    ----------
    fs : float
        Sample rate (Hz) of the recording.
    n : int
        Samples in its window.
    t0 : float
        Time (s) of the window's first sample.
    roles : tuple of str
        Sensor roles it records.
    sensor : dict
        Sensor errors of the simulated view (:func:`sensor_settings`).
    conditions : dict
        :func:`~groanlab.validate.alongside.operating_conditions` of the recording.
    conditioning : Conditioning
        Hum lines, low-pass and spectral band applied to both sides.
    """

    fs: float
    n: int
    t0: float
    roles: tuple[str, ...]
    sensor: dict[str, Any]
    conditions: dict[str, Any]
    conditioning: Conditioning


def alongside(spec: ValidationSpec, meas_rec: Recording) -> Alongside:
    """The :class:`Alongside` settings of the measured recording ``meas_rec``."""
    pad = meas_rec.by_role("pad_accel")
    highpass_hz = analysis_options(spec).get("highpass_hz", DEFAULT_HIGHPASS_HZ)
    conditioning, stick = detection_input(spec, meas_rec,
                                          find_conditioning(meas_rec, highpass_hz))
    floors = noise_floors(meas_rec, stick)
    conditioning = replace(conditioning, noise_density={
        role: 2.0 * sigma ** 2 / meas_rec.by_role(role).rate for role, sigma in floors.items()},
        detection={} if stick is None or not stick.lowpass_hz else {
            "lowpass_hz": stick.lowpass_hz, "resonance_hz": stick.resonance_hz})
    return Alongside(pad.rate, pad.n, pad.t0,
                     tuple(r for r in SENSOR_ROLES if r in meas_rec.roles),
                     sensor_settings(spec, floors),
                     operating_conditions(meas_rec, spec.conditions), conditioning)


def _detection(spec: ValidationSpec, meas_rec: Recording, conditioning: Conditioning,
               hum_free: bool) -> tuple[float, Observation | None]:
    """(stick confidence, observation) of the measurement as the detector gets it with
    or without the hum tones (-inf and None when the analysis fails)."""
    rec = condition(meas_rec, replace(conditioning, detect_hum_free=hum_free))
    try:
        obs = analyse(rec, spec)
    except GroanlabError:
        return -math.inf, None
    value = obs.features.get("stick_confidence")
    return (-math.inf if value is None or math.isnan(value) else float(value)), obs


def detection_input(spec: ValidationSpec, meas_rec: Recording, conditioning: Conditioning
                    ) -> tuple[Conditioning, StickPhases | None]:
    """``conditioning`` without the lines of the measured stick-slip series
    (:func:`~groanlab.validate.conditioning.without_motion_lines`) and with
    ``detect_hum_free`` set: whether the measurement's stick detection is more confident
    (``stick_confidence``) with the hum tones subtracted than as recorded (ties and
    failures: as recorded); both sides then get the same. Also the measurement's stick
    detection so chosen (None when the analysis fails)."""
    confidence, obs = _detection(spec, meas_rec, conditioning, False)
    if obs is not None:
        conditioning = without_motion_lines(
            conditioning, obs.features.get("stick_slip_frequency_hz"))
    if not conditioning.hum_hz:
        return conditioning, None if obs is None else obs.analysis.stick
    confidence_free, obs_free = _detection(spec, meas_rec, conditioning, True)
    hum_free = confidence_free > confidence
    chosen = obs_free if hum_free else obs
    return (replace(conditioning, detect_hum_free=hum_free),
            None if chosen is None else chosen.analysis.stick)


def run_alongside(spec: ValidationSpec, how: Alongside, *,
                  params: Mapping[str, float] | None = None) -> tuple[Model, Recording]:
    """Build the model (with ``params`` on top of the spec's) and simulate its sensors,
    conditioned as the measurement (:func:`~groanlab.validate.conditioning.condition`)."""
    model = build_model(spec.model, how.conditions, params)
    sim_rec = simulate_alongside(model, fs=how.fs, n=how.n, t0=how.t0,
                                 transient_s=spec.model.transient_s, sensor=how.sensor,
                                 roles=how.roles)
    return model, detected_as(condition(sim_rec, how.conditioning), how.conditioning)


def noise_floors(meas_rec: Recording, stick: StickPhases | None = None) -> dict[str, float]:
    """Sensor role -> white-noise sigma (m/s²) of each measured sensor channel.

    From second differences (:func:`~groanlab.signal.intervals.white_noise_sigma`, in
    which a smooth motion cancels), and together no more than the white noise the stick
    detector reads in the quiet stretches of the measured relative acceleration
    (``stick.noise`` over the noise gain of its smoothing,
    :func:`~groanlab.signal.conditioning.noise_gain`): the relative acceleration is one
    channel minus the other, so its noise variance is the sum of theirs
    (:func:`shared_noise`). Second differences also take in what is not smooth at the
    sample rate: a slip a few samples long, an anti-alias filter's or a mounting
    resonance's ringing after every friction jump (a 5 kHz field IMU recording of
    189 Hz stick-slip: 10.1 m/s² from second differences, 1.6 m/s² read by the detector,
    0.9 m/s² added by the chain).
    """
    bound = math.inf
    if stick is not None and stick.lowpass_hz and math.isfinite(stick.noise) \
            and stick.noise > 0:
        bound = stick.noise / noise_gain(stick.fs, stick.lowpass_hz)
    return shared_noise({r: white_noise_sigma(meas_rec.by_role(r).values)
                         for r in SENSOR_ROLES if r in meas_rec.roles}, bound)


def shared_noise(upper: Mapping[str, float], total: float) -> dict[str, float]:
    """Channel sigmas, each at most ``upper[role]``, whose variances sum to at most
    ``total``² (m/s²).

    Each channel's estimate is an upper bound (second differences take in more than the
    noise); the smallest are kept first, and what ``total`` leaves is shared equally by
    the channels whose estimates exceed it (water-filling). Channels whose variances sum
    to less than ``total``² keep their estimates.
    """
    out: dict[str, float] = {}
    left = total ** 2
    for i, (role, sigma) in enumerate(sorted(upper.items(), key=lambda kv: kv[1])):
        share = math.sqrt(max(left, 0.0) / (len(upper) - i)) if math.isfinite(left) \
            else math.inf
        out[role] = min(sigma, share)
        left -= out[role] ** 2
    return {role: out[role] for role in upper}


def sensor_settings(spec: ValidationSpec, floors: Mapping[str, float]) -> dict[str, Any]:
    """Sensor errors of the simulated view: the spec's, with matched noise by default.

    With ``match_noise`` the noise RMS of each sensor is the white-noise floor of the
    measured channel (``floors``, :func:`noise_floors`), drawn with ``seed`` (default 0).
    """
    settings: dict[str, Any] = {k: v for k, v in spec.sensor.items() if k != "match_noise"}
    if spec.sensor.get("match_noise", True):
        settings["noise_rms"] = dict(floors)
        settings.setdefault("seed", 0)
    return settings


def validate_model(spec: ValidationSpec | str | Path, *, recording: str | Path | None = None
             ) -> Validation:
    """Validate the spec's model against its recording (or ``recording``).

    Parameters
    ----------
    spec : ValidationSpec or path
        The spec, or the path of a spec TOML file.
    recording : path, optional
        The recording to use instead of the spec's (one file; batches use
        :func:`groanlab.validate.batch.validate_batch`).

    Returns
    -------
    Validation
        ``.result`` is the JSON-ready dict, ``.passed`` the verdict.

    Raises
    ------
    GroanlabError
        Bad spec, missing recording or channel, unknown preset or parameter.
    """
    if not isinstance(spec, ValidationSpec):
        spec = load_spec(spec)
    build_model(spec.model, {})  # unknown preset, law or parameter: say so before reading
    if recording is None:
        paths = spec.recording_paths()
        if len(paths) != 1:
            raise GroanlabError(f"the spec names {len(paths)} recordings; validate them as "
                                "a batch (groanlab validate with a glob or folder)")
        recording = paths[0]
    raw = measurement(spec, recording)
    how = alongside(spec, raw)
    meas_rec = condition(raw, how.conditioning)
    model, sim_rec = run_alongside(spec, how)
    top = how.conditioning.lowpass_hz
    meas, sim = analyse(meas_rec, spec, lowpass_hz=top), analyse(sim_rec, spec, lowpass_hz=top)
    bounds = (mx.segment_bounds(meas_rec.t_start, meas_rec.t_end, spec.segments)
              if spec.segments >= 2 else None)
    table = score(meas, sim, spec,
                  segments=_segment_pairs(meas_rec, sim_rec, spec, lowpass_hz=top),
                  conditioning=how.conditioning, bounds=bounds)
    pad = meas_rec.by_role("pad_accel")
    result = {
        "verdict": mx.combined_status([row["status"] for row in table.values()]),
        "failed": [name for name, row in table.items() if row["status"] == "fail"],
        "undecided": [name for name, row in table.items() if row["status"] == "undecided"],
        "not_applicable": {name: reason for name, reason in not_applicable(meas, spec).items()
                           if name in spec.metrics and spec.metrics[name].enabled},
        "metrics": table,
        "model": {"name": model.name, "friction": model.friction, "params": dict(model.params),
                  "conditions": model.conditions(),
                  "condition_sources": how.conditions["sources"],
                  "transient_s": spec.model.transient_s},
        "recording": {"path": str(recording), "format": meas_rec.meta.get("format"),
                      "t_from_s": pad.t0, "t_to_s": pad.t_end, "fs_hz": pad.rate,
                      "samples": pad.n,
                      "channels": {s.role: s.meta.get("calibration", s.name)
                                   for s in meas_rec if s.role}},
        "features": {"measured": meas.features, "model": sim.features},
        "settings": {"analysis": analysis_options(spec), "segments": spec.segments,
                     "sensor": how.sensor, "conditioning": how.conditioning.to_dict()},
        "software": software(),
    }
    return Validation(result, meas_rec, sim_rec,
                      {"measured": meas.analysis, "simulated": sim.analysis})
