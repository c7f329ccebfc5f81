"""Running the model alongside a recording: same conditions, rate, duration and sensors.

:func:`measurement` reads a recording through the spec's channel mapping and window;
:func:`operating_conditions` finds the normal force and sliding speed (given, derived
from recorded brake pressure × piston area and wheel speed × friction radius, or from
the recording's metadata); :func:`build_model` makes the model with them;
:func:`simulate_alongside` simulates it over the recording's window (after a discarded
transient), samples its accelerations at the recording's rate as a converter does
(:func:`converter_samples`: band-limited below the new Nyquist frequency, then taken)
and returns what its accelerometers would record
(:func:`~groanlab.validate.sensor.sensor_view`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import sosfilt, sosfilt_zi

from groanlab.engine import simulate
from groanlab.engine.simulate import trajectory
from groanlab.errors import ChannelError, GroanlabError, ParameterError
from groanlab.io import read
from groanlab.models.lumped import Model
from groanlab.models.presets import preset
from groanlab.models.toml import load_model
from groanlab.recording import Recording
from groanlab.signal.filters import butter_sos
from groanlab.validate.sensor import SENSOR_ROLES, sensor_view
from groanlab.validate.spec import ModelSpec, ValidationSpec

#: The model is simulated at this multiple of the recording's rate before its sensors
#: are sampled (:func:`converter_samples`): a friction jump, placed on the next
#: simulated sample, reaches the converter's low-pass at most an eighth of a sample
#: late, as on the test bench, whose analogue stages run at the same multiple
#: (``groanlab.testbench.chain.ANALOGUE_OVERSAMPLING``). At twice the rate the jumps
#: alias: a 10 kHz Seemann-Hetzler case with slips of 0.44 ms showed 102 of its 122
#: stick phases and a mean slip of 1.48 ms to the stick detector (122, 0.48 ms at 8x).
OVERSAMPLING = 8
#: Cutoff of the converter's anti-alias low-pass as a share of the recording's rate (the
#: top of the band the metrics compare, ``conditioning.ANTI_ALIAS_FRACTION``), and its
#: Butterworth order (causal, as an anti-alias filter ahead of a sampler).
CONVERTER_CUTOFF_SHARE = 0.4
CONVERTER_ORDER = 8


def measurement(spec: ValidationSpec, path: str | Path) -> Recording:
    """The recording at ``path``, calibrated by the spec's channels, cut to its window.

    Raises
    ------
    GroanlabError
        Missing file, unreadable format, missing channel, or no pad accelerometer.
    """
    rec = read(path, format=spec.format, channels=spec.channels, fs=spec.fs,
               time_column=spec.time_column)
    if "pad_accel" not in rec.roles:
        raise ChannelError(f"{path}: no pad_accel channel (map one in [channels] or with "
                           f"--pad; roles found: {', '.join(rec.roles) or 'none'})")
    window = rec.window(spec.t_from, spec.t_to)
    if window.duration <= 0:
        raise GroanlabError(f"{path}: the window {spec.t_from}..{spec.t_to} s holds no data "
                            f"(recording spans {rec.t_start:g}..{rec.t_end:g} s)")
    sensors = [window.by_role(r) for r in SENSOR_ROLES if r in window.roles]
    if not all(s.is_uniform for s in sensors) or len({s.n for s in sensors}) > 1:
        window = window.resample(sensors[0].rate)
    return window


def _recorded_mean(rec: Recording, role: str, what: str) -> float:
    try:
        sig = rec.by_role(role)
    except ChannelError:
        raise ChannelError(f"{rec.meta.get('source', 'recording')}: {what} needs a "
                           f"recorded {role} channel (map it in [channels])") from None
    value = float(np.nanmean(sig.values))
    if not np.isfinite(value):
        raise GroanlabError(f"channel {sig.name!r}: {role} has no finite samples")
    return value


def operating_conditions(rec: Recording, conditions: Mapping[str, float]) -> dict[str, Any]:
    """Normal force (N) and sliding speed (m/s) for the model, and where each came from.

    Order of precedence per condition: the spec's value (``normal_force``,
    ``sliding_speed``); recorded ``brake_pressure`` (mean, Pa) × ``piston_area`` (m²) and
    recorded ``wheel_speed`` (mean, rad/s) × ``friction_radius`` (m); the recording's
    metadata ``conditions``; otherwise absent (the model keeps its own value).

    Returns
    -------
    dict
        ``{"normal_force": N or None, "sliding_speed": m/s or None, "sources": {...}}``.
    """
    meta = dict(rec.meta.get("conditions") or {})
    out: dict[str, Any] = {"normal_force": None, "sliding_speed": None, "sources": {}}
    rules = (("normal_force", "piston_area", "brake_pressure"),
             ("sliding_speed", "friction_radius", "wheel_speed"))
    for cond, factor, role in rules:
        if cond in conditions:
            out[cond], source = float(conditions[cond]), "spec"
        elif factor in conditions:
            mean = _recorded_mean(rec, role, f"{factor} in [conditions]")
            out[cond] = abs(mean) * float(conditions[factor])
            source = f"recorded {role} (mean {mean:g}) x {factor} {conditions[factor]:g}"
        elif meta.get(cond) is not None:
            out[cond], source = float(meta[cond]), "recording metadata"
        else:
            continue
        out["sources"][cond] = source
    return out


def base_model(model: ModelSpec) -> Model:
    """The preset or user model of the spec with its friction law (no overrides yet)."""
    if model.preset is not None:
        return preset(model.preset, friction=model.friction)
    if model.file is None:
        raise ParameterError("[model]: give a preset or a file")
    built = load_model(model.file)
    return built.with_params(friction=model.friction) if model.friction else built


def build_model(model: ModelSpec, conditions: Mapping[str, Any],
                params: Mapping[str, float] | None = None) -> Model:
    """The model to run alongside: conditions applied, then the explicit parameters.

    Parameters
    ----------
    model : ModelSpec
        Preset/file, friction law and the spec's parameter overrides.
    conditions : mapping
        :func:`operating_conditions` output.
    params : mapping, optional
        Further overrides (calibration trials), applied last.

    Raises
    ------
    ParameterError
        Unknown preset, law or parameter (named).
    """
    built = base_model(model)
    explicit = {**model.params, **(params or {})}
    given = {k: conditions.get(k) for k in ("normal_force", "sliding_speed")}
    given = {k: v for k, v in given.items()
             if v is not None and built.operating.get(k) not in explicit}
    if given:
        built = built.with_conditions(**given)
    return built.with_params(friction=None, **explicit) if explicit else built


def converter_samples(x: np.ndarray, fs: float, factor: int) -> np.ndarray:
    """Samples at ``fs / factor`` of an acceleration simulated at ``fs``, as a converter takes them.

    A friction force jumps at every stick onset and breakaway, so a lumped model's
    acceleration is not band-limited: read at the recording's rate it aliases, and a
    short slip (a few samples) is smeared over the stick phases around it, where the
    stick detector then finds no quiet run. A converter low-passes before it samples;
    so is the model's acceleration here: a causal Butterworth (order
    :data:`CONVERTER_ORDER`) at :data:`CONVERTER_CUTOFF_SHARE` of the new rate, started
    in its steady state on the first sample, then every ``factor``-th sample
    (``factor`` 1: ``x`` unchanged). Causal as an anti-alias filter ahead of the
    sampler is: it rings after a friction jump, not before it. A zero-phase filter rings
    on both sides, and lengthens every short slip by its pre-ringing (a 10 kHz
    recording of 141 Hz stick-slip, slips of 0.68 ms: the model's detected mean slip
    1.30 ms zero-phase, 0.88 ms causal).
    """
    if factor == 1:
        return np.asarray(x, dtype=float)
    sos = butter_sos("lowpass", fs, CONVERTER_CUTOFF_SHARE * fs / factor, order=CONVERTER_ORDER)
    x = np.asarray(x, dtype=float)
    y, _ = sosfilt(sos, x, zi=sosfilt_zi(sos) * (x[0] if x.size else 0.0))
    return y[::factor]


def simulate_alongside(model: Model, *, fs: float, n: int, t0: float = 0.0,
                       transient_s: float = 0.0,
                       sensor: Mapping[str, Any] | None = None,
                       roles: tuple[str, ...] = SENSOR_ROLES) -> Recording:
    """Simulate ``model`` for ``n`` samples at ``fs`` after a transient, as sensors see it.

    The model runs at :data:`OVERSAMPLING` times ``fs``; its sensor accelerations are
    sampled at ``fs`` through the converter's low-pass (:func:`converter_samples`), the
    other channels (``rel_vel``, ``stick`` ...) every :data:`OVERSAMPLING`-th sample.

    Parameters
    ----------
    model : Model
        The model with the recording's conditions.
    fs : float
        Sample rate (Hz) of the recording.
    n : int
        Number of samples of the recording's window.
    t0 : float
        Time (s) of the window's first sample: the simulated samples are placed on it.
    transient_s : float
        Simulated time (s) discarded first, so that start-up from rest is not compared
        (run as states only, :func:`groanlab.engine.simulate.trajectory`; the window
        is simulated from its end state).
    sensor : mapping, optional
        Sensor errors for :func:`~groanlab.validate.sensor.sensor_view` (default none).
    roles : tuple of str
        Sensor roles to keep.

    Returns
    -------
    Recording
        Only the sensor channels (``n`` samples at ``fs`` from ``t0``), like the rig, so
        that the analysis takes the same route for both; meta ``synthetic``, ``model``,
        ``params``, ``conditions``, ``sensor``.
    """
    if transient_s < 0:
        raise ParameterError(f"transient_s must be >= 0, got {transient_s:g}")
    skip = round(transient_s * fs)
    x0 = None
    if skip > 0:  # the states only, up to the window: nothing recorded of the transient
        x0 = trajectory(model, duration=skip / fs, fs=fs / skip).y[-1]
        if not np.all(np.isfinite(x0)):
            raise GroanlabError(f"model {model.name!r}: the simulation diverged during the "
                                f"{transient_s:g} s transient (non-finite states)")
    sim = simulate(model, duration=(n - 1) / fs, fs=OVERSAMPLING * fs, x0=x0)
    missing = [r for r in roles if r not in sim.roles]
    if missing:
        raise GroanlabError(f"model {model.name!r} has no {', '.join(missing)} sensor")
    view = sensor_view(_sampled(sim, roles, fs), roles=roles, **dict(sensor or {}))
    keep = [view.by_role(r) for r in roles]
    step = f"drop {skip / fs:g} s transient, place on the recording's window at {t0:g} s"
    out = []
    for sig in keep:
        values = sig.values[:n]
        if values.size != n:
            raise GroanlabError(f"simulation gave {values.size} samples of {sig.name}, "
                                f"expected {n}")
        out.append(sig.derive(values, step, fs=fs, t0=t0, time=None))
    return Recording(out, {**sim.meta, "source": f"simulated {model.name}"})


def _sampled(sim: Recording, roles: tuple[str, ...], fs: float) -> Recording:
    """The channels ``roles`` of ``sim`` (simulated at OVERSAMPLING x ``fs``) at ``fs``."""
    out = []
    for role in roles:
        sig = sim.by_role(role)
        if role in SENSOR_ROLES:
            values = converter_samples(sig.values, sig.rate, OVERSAMPLING)
            step = (f"sampled at {fs:g} Hz through a causal anti-alias low-pass at "
                    f"{CONVERTER_CUTOFF_SHARE * fs:g} Hz (run at {OVERSAMPLING}x the rate)")
        else:
            values, step = sig.values[::OVERSAMPLING], f"every {OVERSAMPLING}th sample"
        out.append(sig.derive(values, step, fs=fs, t0=sig.t0, time=None))
    return Recording(out, dict(sim.meta))
