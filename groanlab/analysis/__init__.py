"""Analysis of one recording, measured or simulated: the one code path validation uses.

:func:`analyze` answers the first questions about a creep-groan recording: is it
stick-slip, when, at what frequency, how much of the time does the pad stick, where is
the spectral energy? It picks the channels by role (or as named), checks them, and
calls the pure functions of :mod:`groanlab.signal`:

- stick phases from the pad and disc channels (:func:`~groanlab.signal.stickslip.stick_phases`),
  else from a ``stick`` flag, a ``rel_vel`` channel or the drops of a friction force;
- slip events of a friction-force channel (:func:`~groanlab.signal.slipevents.force_events`);
- the PSD of the pad displacement (pad acceleration integrated twice with drift
  control, or ``pad_disp``), its dominant frequency, r200, spectral centroid,
  harmonics and the subharmonic of period doubling;
- groan episodes (:func:`~groanlab.signal.slipevents.groan_episodes`).

Problems with a channel are errors (NaN-filled, constant, too short) or entries of
``Analysis.warnings`` (some NaN, clipped, resampled), never a silent number.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groanlab.analysis.inputs import Inputs, pick_inputs
from groanlab.errors import DataQualityWarning, ParameterError
from groanlab.recording import Recording, Signal
from groanlab.signal import filters, phases, slipevents, spectral, stickslip

#: Default high-pass cutoff (Hz) of the integration drift control; stick detection
#: removes offsets with a running median over ``1 / highpass_hz`` seconds.
DEFAULT_HIGHPASS_HZ = 2.0

#: Keyword options of :func:`analyze` and their defaults (the one list).
OPTIONS: dict[str, Any] = {
    "order": 4,                 # Butterworth order of every high-pass
    "enter_sigma": 3.0,         # stick starts below this many noise sigmas
    "exit_sigma": 5.0,          # ... and ends (breakaway) above this many
    "enter_s": 5e-4,            # s below the enter threshold to start a stick phase
    "min_stick_s": 1e-3,        # shortest stick phase (s)
    "min_slip_s": 1e-3,         # shortest slip (s)
    "level_tolerance": 0.1,     # share of the slip-velocity range (steady sliding test)
    "rel_vel_threshold": None,  # m/s, stick when |rel_vel| below (rel_vel route)
    "despike_s": 0.01,          # running median of the force route (s)
    "drop_window_s": 0.05,      # longest force drop (s)
    "threshold_sigma": 6.0,     # smallest force drop in noise sigmas
    "nperseg": None,            # Welch segment (samples), default about 1 Hz bins
    "band_hz": 200.0,           # upper edge of the r200 band (Hz)
    "n_harmonics": 5,           # harmonics looked for
    "prominence_db": 10.0,      # a spectral line stands this far above its floor
    "max_gap_s": None,          # breakaways further apart start a new episode (s)
    "min_cycles": 3,            # fewest breakaways in an episode
}


@dataclass(frozen=True)
class Analysis:
    """Result of :func:`analyze`; :meth:`to_dict` is the JSON of ``groanlab analyze``.

    Attributes
    ----------
    features : dict
        Scalars: ``stick_slip_frequency_hz``, ``stick_fraction``, ``n_stick_phases``,
        ``mean_stick_s``, ``mean_slip_s``, ``stick_confidence``, ``dominant_frequency_hz``,
        ``r200``, ``spectral_centroid_hz``, and with a force channel ``n_force_events``,
        ``mean_force_period_s``, ``mean_force_drop``.
    stick : StickPhases or None
        The stick phases (intervals in s, mask, noise, threshold, confidence).
    force_events : ForceEvents or None
        Slip events of the friction-force channel.
    harmonics : dict
        Harmonic and subharmonic lines of the spectrum (period doubling).
    episodes : tuple of Episode
        Groan episodes.
    psds : dict
        Role -> ``(f [Hz], S [unit²/Hz])``: ``pad_disp`` (the spectral features) and the
        measured channels used.
    rel_vel, stick_signal : Signal or None
        Relative velocity (m/s) and 0/1 stick state, on the analysed samples.
    channels, settings : dict
        Role -> channel used; every setting the analysis used.
    warnings : tuple of str
        What is suspicious about the input or the result.
    """

    features: Mapping[str, Any]
    stick: phases.StickPhases | None = None
    force_events: slipevents.ForceEvents | None = None
    harmonics: Mapping[str, Any] = field(default_factory=dict)
    episodes: tuple[slipevents.Episode, ...] = ()
    psds: Mapping[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    rel_vel: Signal | None = None
    stick_signal: Signal | None = None
    channels: Mapping[str, str] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def stick_intervals(self) -> np.ndarray:
        """Stick phases as an (n, 2) array of start/end times (s)."""
        return self.stick.intervals if self.stick is not None else np.empty((0, 2))

    @property
    def breakaways(self) -> np.ndarray:
        """Breakaway (slip start) times (s)."""
        return self.stick.breakaways if self.stick is not None else np.empty(0)

    def __getitem__(self, key: str) -> Any:
        return self.features[key]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: the features, stick intervals, breakaways, harmonics,
        episodes, channels, settings and warnings (SI units, snake_case keys)."""
        return {
            **self.features,
            "stick_intervals": self.stick_intervals.tolist(),
            "breakaways": self.breakaways.tolist(),
            "harmonics": dict(self.harmonics),
            "episodes": [e.to_dict() for e in self.episodes],
            "channels": dict(self.channels),
            "settings": dict(self.settings),
            "warnings": list(self.warnings),
        }


def _options(given: Mapping[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(given) - set(OPTIONS))
    if unknown:
        raise ParameterError(f"analyze: unknown option(s) {', '.join(unknown)} "
                             f"(known: {', '.join(OPTIONS)})")
    merged = {**OPTIONS, **given}
    for name, default in OPTIONS.items():
        value = merged[name]
        if isinstance(default, int) and not isinstance(default, bool):
            if not float(value).is_integer() or value < 1:
                raise ParameterError(f"analyze: option {name} must be a whole number >= 1, "
                                     f"got {value}")
            merged[name] = int(value)
        elif isinstance(default, float) and not (np.isfinite(value) and value > 0):
            raise ParameterError(f"analyze: option {name} must be a number > 0, got {value}")
    return merged


def _stick(inp: Inputs, opt: Mapping[str, Any], highpass_hz: float) -> tuple[
        phases.StickPhases | None, str]:
    if inp.pad is not None and inp.pad_kind in ("accel", "vel"):
        disc = inp.disc.values if inp.disc is not None else None
        found = stickslip.stick_phases(
            inp.pad.values, disc, inp.fs, kind=inp.pad_kind, t0=inp.pad.t0,
            baseline_s=1.0 / highpass_hz, enter_sigma=opt["enter_sigma"],
            exit_sigma=opt["exit_sigma"], enter_s=opt["enter_s"],
            min_stick_s=opt["min_stick_s"], min_slip_s=opt["min_slip_s"],
            level_tolerance=opt["level_tolerance"])
        return found, "pad-disc relative acceleration" if inp.pad_kind == "accel" else (
            "pad-disc relative velocity")
    if inp.stick_flag is not None:
        sig = inp.stick_flag
        rel = inp.rel_vel.values if inp.rel_vel is not None and inp.rel_vel.n == sig.n else None
        return stickslip.stick_from_mask(sig.values > 0.5, sig.fs, t0=sig.t0,
                                         rel_vel=rel), "stick channel"
    if inp.rel_vel is not None:
        sig = inp.rel_vel
        return stickslip.stick_from_rel_vel(
            sig.values, sig.fs, t0=sig.t0, threshold=opt["rel_vel_threshold"],
            min_stick_s=opt["min_stick_s"], min_slip_s=opt["min_slip_s"]), "rel_vel threshold"
    return None, "none"


def _spectrum(inp: Inputs, opt: Mapping[str, Any], highpass_hz: float,
              notes: list[str]) -> tuple[dict, str]:
    """PSDs by role; the ``pad_disp`` entry carries the spectral features."""
    psds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    nperseg = opt["nperseg"]
    for sig in (inp.pad, inp.disc):
        if sig is not None and sig.role:
            psds[sig.role] = spectral.welch_psd(sig.values, sig.fs, nperseg=nperseg)
    if inp.pad_disp is not None:
        disp, source = inp.pad_disp.values, f"{inp.pad_disp.name} (pad_disp)"
        fs = inp.pad_disp.fs
    elif inp.pad is not None:
        fs = inp.pad.fs
        if inp.pad_kind == "accel":
            disp = filters.integrate_twice(inp.pad.values, fs, highpass_hz=highpass_hz,
                                           order=opt["order"])
            source = f"{inp.pad.name} integrated twice, high-pass {highpass_hz:g} Hz"
        else:
            disp = filters.integrate(inp.pad.values, fs, highpass_hz=highpass_hz,
                                     order=opt["order"], edges="mirror")
            source = f"{inp.pad.name} integrated once, high-pass {highpass_hz:g} Hz"
    else:
        other = inp.rel_vel or inp.force
        if other is None:
            return psds, "none"
        notes.append(f"no pad channel: spectral features computed on {other.name!r}, "
                     "not on the pad displacement")
        disp, fs, source = other.values - np.mean(other.values), other.fs, other.name
    psds["pad_disp"] = spectral.welch_psd(disp, fs, nperseg=nperseg)
    return psds, source


def _features(stick, events, psd, opt, highpass_hz) -> tuple[dict, dict]:
    nan = float("nan")
    feats: dict[str, Any] = {
        "stick_slip_frequency_hz": nan, "stick_fraction": nan, "n_stick_phases": 0,
        "mean_stick_s": nan, "mean_slip_s": nan, "stick_confidence": nan,
        "dominant_frequency_hz": nan, "r200": nan, "spectral_centroid_hz": nan}
    if stick is not None:
        feats.update(stick_slip_frequency_hz=stick.stick_slip_frequency_hz,
                     stick_fraction=stick.stick_fraction, n_stick_phases=stick.n_stick_phases,
                     mean_stick_s=stick.mean_stick_s, mean_slip_s=stick.mean_slip_s,
                     stick_confidence=stick.confidence)
    if events is not None:
        feats.update(n_force_events=events.n_events, mean_force_period_s=events.mean_period_s,
                     mean_force_drop=events.mean_drop)
    harmonics: dict[str, Any] = {}
    if psd is not None:
        f, S = psd
        f_min = max(float(f[1]), highpass_hz)
        if f_min < f[-1]:
            dom = spectral.dominant_frequency(f, S, f_min=f_min)
            harmonics = spectral.harmonic_peaks(f, S, f0=dom, n_harmonics=opt["n_harmonics"],
                                                prominence_db=opt["prominence_db"])
            feats["dominant_frequency_hz"] = dom
        feats["r200"] = spectral.band_power_ratio(f, S, f_band=opt["band_hz"])
        feats["spectral_centroid_hz"] = spectral.spectral_centroid(f, S)
        feats["period_doubling"] = bool(harmonics.get("period_doubling", False))
    return feats, harmonics


def analyze(rec: Recording, *, pad: str | None = None, disc: str | None = None,
            force: str | None = None, t_from: float | None = None, t_to: float | None = None,
            highpass_hz: float = DEFAULT_HIGHPASS_HZ, **options: Any) -> Analysis:
    """Stick-slip and spectral analysis of a recording (measured or simulated alike).

    Parameters
    ----------
    rec : Recording
        The recording.
    pad, disc, force : str, optional
        Channel names of the pad and disc accelerations (or velocities) and of the
        friction force; default by role (``pad_accel``/``pad_vel``, ``disc_accel``/
        ``disc_vel``, ``friction_force``).
    t_from, t_to : float, optional
        Analysis window (s from the recording start).
    highpass_hz : float
        Cutoff (Hz) of the zero-phase high-pass after each integration (pad
        displacement); stick detection removes offsets and drift with a running median
        over ``1 / highpass_hz`` seconds.
    **options
        See :data:`OPTIONS` (thresholds, minimum durations, spectral settings, episode
        grouping). Unknown names raise :class:`~groanlab.errors.ParameterError`.

    Returns
    -------
    Analysis
    """
    opt = _options(options)
    if not (np.isfinite(highpass_hz) and highpass_hz > 0):
        raise ParameterError(f"analyze: highpass_hz must be > 0, got {highpass_hz}")
    notes: list[str] = list(rec.meta.get("warnings", []))
    inp = pick_inputs(rec.window(t_from, t_to), pad=pad, disc=disc, force=force,
                      notes=notes)
    stick, method = _stick(inp, opt, highpass_hz)
    events = None
    if inp.force is not None:
        events = slipevents.force_events(inp.force.values, inp.force.fs, t0=inp.force.t0,
                                         despike_s=opt["despike_s"],
                                         drop_window_s=opt["drop_window_s"],
                                         threshold_sigma=opt["threshold_sigma"])
        if stick is None:
            stick, method = events.stick_phases(), "friction-force drops"
    if stick is None:
        notes.append("no pad, rel_vel, stick or friction-force channel: no stick phases")
    elif stick.n_stick_phases == 0:
        notes.append(f"no stick phase found ({method}): sliding throughout, or the "
                     "threshold is above the motion")
    psds, spectrum_source = _spectrum(inp, opt, highpass_hz, notes)
    feats, harmonics = _features(stick, events, psds.get("pad_disp"), opt, highpass_hz)
    episodes: tuple[slipevents.Episode, ...] = ()
    if stick is not None:
        rms_of = inp.pad_filtered(highpass_hz, opt["order"]) if method.startswith("pad") else (
            None if inp.force is None else inp.force.values - np.median(inp.force.values))
        breakaways = events.peaks if method == "friction-force drops" else None
        episodes = tuple(slipevents.groan_episodes(
            stick, breakaways=breakaways, values=rms_of, max_gap_s=opt["max_gap_s"],
            min_cycles=opt["min_cycles"]))
    rel_vel_sig, stick_sig = _signals(inp, stick, method)
    for note in notes[len(rec.meta.get("warnings", [])):]:
        warnings.warn(note, DataQualityWarning, stacklevel=2)
    settings = {"highpass_hz": highpass_hz, "t_from": t_from, "t_to": t_to,
                "stick_method": method, "spectrum": spectrum_source, "fs": inp.fs, **opt}
    if stick is not None:
        settings.update(stick_noise=stick.noise, stick_threshold=stick.threshold)
    return Analysis(features=feats, stick=stick, force_events=events, harmonics=harmonics,
                    episodes=episodes, psds=psds, rel_vel=rel_vel_sig, stick_signal=stick_sig,
                    channels=inp.channels, settings=settings, warnings=tuple(notes))


def _signals(inp: Inputs, stick, method: str) -> tuple[Signal | None, Signal | None]:
    """The relative velocity and the 0/1 stick state as Signals on the analysed samples."""
    if stick is None:
        return None, None
    base = inp.pad or inp.stick_flag or inp.rel_vel or inp.force
    meta = {"role": "stick", "source": "groanlab.analysis"}
    stick_sig = Signal("stick", stick.mask.astype(np.float64), unit="1", fs=stick.fs,
                       t0=stick.t0, meta=meta, history=(*base.history, f"stick: {method}"))
    rel_vel_sig = None
    if stick.rel_vel is not None:
        rel_vel_sig = Signal("rel_vel", stick.rel_vel, unit="m/s", fs=stick.fs, t0=stick.t0,
                             meta={"role": "rel_vel", "source": "groanlab.analysis"},
                             history=(*base.history, f"relative velocity: {method}, "
                                      "zero in every stick phase"))
    return rel_vel_sig, stick_sig
