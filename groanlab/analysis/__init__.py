"""Analysis of one recording, measured or simulated: the one code path validation uses.

:func:`analyze` answers the first questions about a creep-groan recording: is it
stick-slip, when, at what frequency, how much of the time does the pad stick, where is
the spectral energy? It picks the channels by role (or as named), checks them, and
calls the pure functions of :mod:`groanlab.signal`:

- stick phases from the pad and disc channels (:func:`~groanlab.signal.stickslip.stick_phases`),
  else from a ``stick`` flag, a ``rel_vel`` channel or the drops of a friction force;
- slip events of a friction-force channel (:func:`~groanlab.signal.slipevents.force_events`);
- whether it is stick-slip at all (:mod:`groanlab.analysis.groan`,
  :mod:`groanlab.signal.evidence`): ``groan``, ``groan_confidence``; without it no
  stick phase, no episode and ``stick_fraction`` null with a reason;
- the PSD of the pad acceleration: groan frequency and level in the groan band,
  harmonics of the stick-slip frequency and the subharmonic of period doubling;
- the PSD of the pad displacement (pad acceleration integrated twice with drift
  control, or ``pad_disp``): r200 and spectral centroid (Seemann-Hetzler);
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

from groanlab.analysis import groan as verdicts
from groanlab.analysis.inputs import Inputs, pick_inputs
from groanlab.analysis.methods import StickMethod
from groanlab.errors import DataQualityWarning, GroanlabError, ParameterError
from groanlab.recording import Recording, Signal
from groanlab.signal import filters, groan, phases, slipevents, spectral, stickslip

#: Default high-pass cutoff (Hz) of the integration drift control; stick detection
#: removes offsets with a running median over ``1 / highpass_hz`` seconds.
DEFAULT_HIGHPASS_HZ = 2.0

#: Keyword options of :func:`analyze` and their defaults (the one list).
OPTIONS: dict[str, Any] = {
    "order": 4,                 # Butterworth order of every high-pass
    "enter_sigma": 3.0,         # stick starts below this many noise sigmas
    "exit_sigma": 5.0,          # ... and ends (breakaway) above this many
    "enter_s": None,            # s below the enter threshold (default from the cycle)
    "min_stick_s": None,        # shortest stick phase (s; default from the cycle)
    "min_slip_s": None,         # shortest slip (s; default from the cycle)
    "level_tolerance": 0.25,    # share of the slip-velocity range (steady sliding test)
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
    "groan_band_hz": groan.GROAN_BAND_HZ,  # band of groan frequency and level (Hz)
}


@dataclass(frozen=True)
class Analysis:
    """Result of :func:`analyze`; :meth:`to_dict` is the JSON of ``groanlab analyze``.

    Attributes
    ----------
    features : dict
        ``groan``, ``groan_confidence``, ``groan_band_hz``, ``groan_frequency_hz``,
        ``level_rms_m_s2``, ``level_rms_g``, ``burst_rate_hz``,
        ``stick_slip_frequency_hz``, ``stick_fraction`` (null without stick-slip, then
        ``stick_fraction_reason`` says why), ``n_stick_phases``, ``mean_stick_s``,
        ``mean_slip_s``, ``stick_confidence``, ``r200``, ``spectral_centroid_hz``,
        ``period_doubling``; with a microphone ``spl_db``, ``spl_dba``; with a force
        channel ``n_force_events``, ``mean_force_period_s``, ``mean_force_drop``.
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

    #: Features a ``repr`` shows, with their units.
    SHOWN = (("groan_frequency_hz", "Hz"), ("stick_slip_frequency_hz", "Hz"),
             ("burst_rate_hz", "Hz"), ("stick_fraction", ""), ("n_stick_phases", ""),
             ("mean_stick_s", "s"), ("mean_slip_s", "s"), ("level_rms_m_s2", "m/s²"),
             ("r200", ""), ("spectral_centroid_hz", "Hz"), ("spl_db", "dB"))

    def _rows(self) -> list[tuple[str, str]]:
        def fmt(value: Any, unit: str) -> str:
            if isinstance(value, float):
                return f"{value:.4g} {unit}".strip()
            return "-" if value is None else f"{value} {unit}".strip()

        f = self.features
        rows = [("groan", f"{'yes' if f.get('groan') else 'no'} (confidence "
                          f"{fmt(f.get('groan_confidence'), '')})")]
        rows += [(k, fmt(f[k], unit)) for k, unit in self.SHOWN if k in f]
        rows.append(("episodes", str(len(self.episodes))))
        rows.append(("channels", ", ".join(f"{r}={c}" for r, c in self.channels.items())
                     or "-"))
        return rows

    def __repr__(self) -> str:
        lines = ["Analysis", *(f"  {k}: {v}" for k, v in self._rows())]
        lines += [f"  warning: {w[:140]}" for w in self.warnings[:3]]
        if len(self.warnings) > 3:
            lines.append(f"  ... {len(self.warnings) - 3} more warnings")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        from groanlab.recording import html_table

        return html_table("Analysis", ("result", "value"),
                          [*self._rows(), *(("warning", w) for w in self.warnings)])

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
    try:
        merged["groan_band_hz"] = groan.check_band(merged["groan_band_hz"])
    except GroanlabError as exc:
        raise ParameterError(f"analyze: option groan_band_hz: {exc}") from None
    for name in ("enter_s", "min_stick_s", "min_slip_s"):
        value = merged[name]
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ParameterError(f"analyze: option {name} must be a number > 0, got {value}")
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
        phases.StickPhases | None, StickMethod]:
    if inp.pad is not None and inp.pad_kind in ("accel", "vel"):
        disc = inp.disc.values if inp.disc is not None else None
        found = stickslip.stick_phases(
            inp.pad.values, disc, inp.pad.rate, kind=inp.pad_kind, t0=inp.pad.t0,
            baseline_s=1.0 / highpass_hz, enter_sigma=opt["enter_sigma"],
            exit_sigma=opt["exit_sigma"], enter_s=opt["enter_s"],
            min_stick_s=opt["min_stick_s"], min_slip_s=opt["min_slip_s"],
            level_tolerance=opt["level_tolerance"])
        return found, (StickMethod.PAD_ACCEL if inp.pad_kind == "accel"
                       else StickMethod.PAD_VEL)
    if inp.stick_flag is not None:
        sig = inp.stick_flag
        rel = inp.rel_vel.values if inp.rel_vel is not None and inp.rel_vel.n == sig.n else None
        return stickslip.stick_from_mask(sig.values > 0.5, sig.rate, t0=sig.t0,
                                         rel_vel=rel), StickMethod.STICK_CHANNEL
    if inp.rel_vel is not None:
        sig = inp.rel_vel
        return stickslip.stick_from_rel_vel(
            sig.values, sig.rate, t0=sig.t0, threshold=opt["rel_vel_threshold"],
            min_stick_s=opt["min_stick_s"], min_slip_s=opt["min_slip_s"]), StickMethod.REL_VEL
    return None, StickMethod.NONE


def _spectrum(inp: Inputs, opt: Mapping[str, Any], highpass_hz: float,
              notes: list[str]) -> tuple[dict, str]:
    """PSDs by role; the ``pad_disp`` entry carries the spectral features."""
    psds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    nperseg = opt["nperseg"]
    for sig in (inp.pad, inp.disc):
        if sig is not None and sig.role:
            psds[sig.role] = spectral.welch_psd(sig.values, sig.rate, nperseg=nperseg)
    if inp.pad_disp is not None:
        disp, source = inp.pad_disp.values, f"{inp.pad_disp.name} (pad_disp)"
        fs = inp.pad_disp.rate
    elif inp.pad is not None:
        fs = inp.pad.rate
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
        disp, fs, source = other.values - np.mean(other.values), other.rate, other.name
    psds["pad_disp"] = spectral.welch_psd(disp, fs, nperseg=nperseg)
    return psds, source


def _acceleration_psd(inp: Inputs) -> tuple[np.ndarray, np.ndarray] | None:
    """The pad-acceleration PSD of the groan features (m²/s⁴/Hz, bins of fs / n): measured,
    or from a velocity times (2 pi f)²."""
    if inp.pad is None:
        return None
    f, S = groan.groan_spectrum(inp.pad.values, inp.pad.rate)
    return (f, S) if inp.pad_kind == "accel" else (f, S * (2 * np.pi * f) ** 2)


def _spectral_features(feats: dict, psds: dict, accel_psd, fundamental: float, opt,
                       highpass_hz: float, hum: tuple) -> dict:
    """Groan frequency and level (pad acceleration), r200 and centroid (pad displacement,
    Seemann-Hetzler), harmonics of ``fundamental`` (pad acceleration, else displacement)."""
    band = opt["groan_band_hz"]
    nan = float("nan")
    feats.update(groan_frequency_hz=nan, level_rms_m_s2=nan, level_rms_g=nan)
    if accel_psd is not None:
        f, S = accel_psd
        hum = groan.hum_off_groan_lines(hum, fundamental, float(f[1] - f[0]))
        feats.update(verdicts.acceleration_features(f, S, band, exclude=hum))
    harmonics: dict[str, Any] = {}
    disp = psds.get("pad_disp")
    if disp is not None:
        feats["r200"] = spectral.band_power_ratio(*disp, f_band=opt["band_hz"])
        feats["spectral_centroid_hz"] = spectral.spectral_centroid(*disp)
    line_psd = accel_psd if accel_psd is not None else disp
    f0 = fundamental if np.isfinite(fundamental) else feats["groan_frequency_hz"]
    if line_psd is not None and np.isfinite(f0) and f0 > 0:
        harmonics = spectral.harmonic_peaks(*line_psd, f0=f0, n_harmonics=opt["n_harmonics"],
                                            prominence_db=opt["prominence_db"])
    feats["period_doubling"] = bool(harmonics.get("period_doubling", False))
    return harmonics


def _stick_features(feats: dict, found: verdicts.Verdict, breakaways, episodes) -> None:
    """Stick-slip features of the verdict: null (and a reason) without stick-slip."""
    stick = found.stick
    nan = float("nan")
    feats.update(groan=found.groan, groan_confidence=found.confidence,
                 stick_slip_frequency_hz=None, stick_fraction=None,
                 stick_fraction_reason=found.reason, n_stick_phases=0, mean_stick_s=nan,
                 mean_slip_s=nan, stick_confidence=nan, burst_rate_hz=None)
    if stick is None or not found.groan:
        return
    if breakaways is None:
        breakaways = stick.breakaways
    feats.update(
        stick_slip_frequency_hz=verdicts.stick_slip_rate(episodes, breakaways,
                                                         stick.stick_slip_frequency_hz),
        stick_fraction=stick.stick_fraction, n_stick_phases=stick.n_stick_phases,
        mean_stick_s=stick.mean_stick_s, mean_slip_s=stick.mean_slip_s,
        stick_confidence=stick.confidence, burst_rate_hz=groan.burst_rate(breakaways))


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
    try:
        return _analyze(rec, pad=pad, disc=disc, force=force, t_from=t_from, t_to=t_to,
                        highpass_hz=highpass_hz, options=options)
    except GroanlabError as exc:  # from the signal functions, which know no file
        source = str(rec.meta.get("source") or "")
        if not source or source in str(exc) or exc.parameters:  # about an argument
            raise
        raise type(exc)(f"{source}: {exc}") from None


def _analyze(rec: Recording, *, pad: str | None, disc: str | None, force: str | None,
             t_from: float | None, t_to: float | None, highpass_hz: float,
             options: Mapping[str, Any]) -> Analysis:
    """:func:`analyze` of a recording; errors not yet naming its file."""
    opt = _options(options)
    if not (np.isfinite(highpass_hz) and highpass_hz > 0):
        raise ParameterError(f"analyze: highpass_hz must be > 0, got {highpass_hz}")
    notes: list[str] = list(rec.meta.get("warnings", []))
    inp = pick_inputs(rec.window(t_from, t_to), pad=pad, disc=disc, force=force,
                      notes=notes)
    stick, method = _stick(inp, opt, highpass_hz)
    events = None
    if inp.force is not None:
        events = slipevents.force_events(inp.force.values, inp.force.rate, t0=inp.force.t0,
                                         despike_s=opt["despike_s"],
                                         drop_window_s=opt["drop_window_s"],
                                         threshold_sigma=opt["threshold_sigma"])
        if stick is None:
            stick, method = events.stick_phases(), StickMethod.FORCE_DROPS
    if stick is None:
        notes.append("no pad, rel_vel, stick or friction-force channel: no stick phases")
    found = verdicts.verdict(stick, method, events=events)
    breakaways = (events.peaks if events is not None and method is StickMethod.FORCE_DROPS
                  else None)
    episodes: tuple[slipevents.Episode, ...] = ()
    if found.groan and found.stick is not None:
        rms_of = inp.pad_filtered(highpass_hz, opt["order"]) if method.from_pad else (
            None if inp.force is None else inp.force.values - np.median(inp.force.values))
        episodes = tuple(slipevents.groan_episodes(
            found.stick, breakaways=breakaways, values=rms_of, max_gap_s=opt["max_gap_s"],
            min_cycles=opt["min_cycles"]))
    psds, spectrum_source = _spectrum(inp, opt, highpass_hz, notes)
    feats: dict[str, Any] = {"groan_band_hz": list(opt["groan_band_hz"]),
                             "r200": float("nan"), "spectral_centroid_hz": float("nan")}
    _stick_features(feats, found, breakaways, episodes)
    if events is not None:
        feats.update(n_force_events=events.n_events, mean_force_period_s=events.mean_period_s,
                     mean_force_drop=events.mean_drop)
    accel_psd = _acceleration_psd(inp)
    fundamental = feats["stick_slip_frequency_hz"] or float("nan")
    harmonics = _spectral_features(feats, psds, accel_psd, fundamental, opt, highpass_hz,
                                   stick.hum_hz if stick is not None else ())
    if inp.microphone is not None:
        _sound(feats, inp.microphone, psds, notes)
    _notes(notes, feats, stick, found, accel_psd, inp)
    rel_vel_sig, stick_sig = _signals(inp, found.stick, method)
    for note in notes[len(rec.meta.get("warnings", [])):]:
        warnings.warn(note, DataQualityWarning, stacklevel=3)
    settings = {"highpass_hz": highpass_hz, "t_from": t_from, "t_to": t_to,
                "stick_method": method, "spectrum": spectrum_source, "fs": inp.fs, **opt,
                "groan_threshold": verdicts.GROAN_THRESHOLD, "groan_evidence": found.evidence}
    settings["groan_band_hz"] = list(opt["groan_band_hz"])
    if accel_psd is not None:
        settings["spectral_resolution_hz"] = float(accel_psd[0][1] - accel_psd[0][0])
    if stick is not None:
        settings.update(stick_noise=stick.noise, stick_threshold=stick.threshold,
                        stick_period_s=stick.period_s, hum_hz=list(stick.hum_hz),
                        detection_lowpass_hz=stick.lowpass_hz,
                        sensor_resonance_hz=stick.resonance_hz)
    return Analysis(features=feats, stick=found.stick, force_events=events,
                    harmonics=harmonics, episodes=episodes, psds=psds, rel_vel=rel_vel_sig,
                    stick_signal=stick_sig, channels=inp.channels, settings=settings,
                    warnings=tuple(notes))


def _sound(feats: dict, mic: Signal, psds: dict, notes: list[str]) -> None:
    """``spl_db``/``spl_dba`` of a microphone channel in Pa (a note otherwise)."""
    if mic.unit != "Pa":
        notes.append(f"microphone channel {mic.name!r} is in {mic.unit!r}, not Pa: no sound "
                     "pressure level")
        return
    psds["microphone"] = spectral.welch_psd(mic.values - np.mean(mic.values), mic.rate)
    feats.update(verdicts.sound_features(*psds["microphone"]))


#: Pad vibration this many stick-detection noise sigmas (band RMS) counts as strong.
STRONG_VIBRATION_SIGMAS = 10.0


def _notes(notes: list[str], feats: dict, stick, found, accel_psd, inp: Inputs) -> None:
    """Warnings on the verdict and on the resolution of the frequencies reported."""
    if accel_psd is not None and inp.pad is not None:
        df = float(accel_psd[0][1] - accel_psd[0][0])
        notes.extend(verdicts.resolution_notes(feats, df=df, duration=inp.pad.duration))
    if stick is None or found.groan:
        return
    level = feats.get("level_rms_m_s2")
    if (np.isfinite(stick.noise) and stick.noise > 0 and level is not None
            and np.isfinite(level) and level >= STRONG_VIBRATION_SIGMAS * stick.noise):
        notes.append(f"vibration is strong ({level:.3g} m/s² RMS in the groan band, "
                     f"{level / stick.noise:.0f} times the detection noise) but no stick-slip "
                     f"was found ({found.reason}): sliding, or stick phases the detector "
                     "cannot resolve")
    else:
        notes.append(f"no stick-slip found: {found.reason}")


def _signals(inp: Inputs, stick, method: StickMethod) -> tuple[Signal | None, Signal | None]:
    """The relative velocity and the 0/1 stick state as Signals on the analysed samples."""
    if stick is None:
        return None, None
    base = inp.pad or inp.stick_flag or inp.rel_vel or inp.force
    past = base.history if base is not None else ()
    meta = {"role": "stick", "source": "groanlab.analysis"}
    stick_sig = Signal("stick", stick.mask.astype(np.float64), unit="1", fs=stick.fs,
                       t0=stick.t0, meta=meta, history=(*past, f"stick: {method}"))
    rel_vel_sig = None
    if stick.rel_vel is not None:
        rel_vel_sig = Signal("rel_vel", stick.rel_vel, unit="m/s", fs=stick.fs, t0=stick.t0,
                             meta={"role": "rel_vel", "source": "groanlab.analysis"},
                             history=(*past, f"relative velocity: {method}, "
                                      "zero in every stick phase"))
    return rel_vel_sig, stick_sig
