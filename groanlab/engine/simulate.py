"""``simulate(model, duration=, fs=)``: a model's response as a :class:`Recording`.

The channels are the model's sensors (named and with roles like a measurement, SI
units) plus the stick flag ``stick`` (per contact: ``stick``, ``stick_1`` ...), so the
analysis and the writers work on simulated and measured recordings alike.
``rec.meta["simulation"]`` holds the located stick/slip transitions, the run statistics
and the features of :func:`features`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.analysis.groan import acceleration_features
from groanlab.engine import kernel
from groanlab.engine.arrays import model_arrays
from groanlab.engine.kernel import (
    ATOL,
    F_FIRST_ONSET,
    F_LAST_ONSET,
    F_ONSETS,
    F_RECORDED,
    F_REJECTED,
    F_RHS,
    F_STEPS,
    F_STICK_TIME,
    F_STIFF_STEPS,
    F_TRANSITIONS,
    F_VMAX,
    F_VMIN,
    METHOD_AUTO,
    METHOD_DOP853,
    METHOD_DOPRI,
    METHOD_RODAS,
    RTOL,
    KernelResult,
    Outputs,
    Tolerances,
)
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model
from groanlab.recording import Recording, Signal
from groanlab.signal import spectral
from groanlab.signal.groan import GROAN_BAND_HZ, groan_spectrum

MAX_TRANSITIONS = 1_000_000
#: Integration methods (``method=``): name -> (kernel code, description).
METHODS = {
    "auto": (METHOD_AUTO, "Dormand-Prince 5(4) (DOP853 at rtol <= 5e-9), Rodas5P where stiff"),
    "dopri5": (METHOD_DOPRI, "Dormand-Prince 5(4)"),
    "rodas5p": (METHOD_RODAS, "Rosenbrock Rodas5P"),
    "dop853": (METHOD_DOP853, "Dormand-Prince 8(5,3)"),
}
#: Methods that need smooth friction laws on every contact.
SMOOTH_ONLY = ("rodas5p", "dop853")


def resolve_method(model: Model, method: str = "auto") -> str:
    """The integration method a run of ``model`` uses (a key of :data:`METHODS`).

    ``"auto"`` (the default): for a model whose contacts all use smooth laws (or that has
    none), the kernel runs an explicit method -- Dormand-Prince 5(4), or DOP853 (8th
    order) when ``rtol <= 5e-9`` -- and switches to Rodas5P (linearly implicit, L-stable)
    where the steps become stability-bound -- the stick phases, where the steep slope of
    the law through ``v_rel = 0`` makes the system stiff -- and back when they are not
    (:mod:`groanlab.engine.kernel`, ``STIFF_*``). A model with a switch law (Coulomb,
    Stribeck) always runs Dormand-Prince 5(4) with the exact switch model, so ``"auto"``
    resolves to ``"dopri5"`` there and ``"rodas5p"`` and ``"dop853"`` are refused.
    """
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    smooth = all(c.law_kind == "smooth" for c in model.contacts)
    if method == "auto":
        return "auto" if smooth else "dopri5"
    if method in SMOOTH_ONLY and not smooth:
        raise ParameterError(f"method {method} needs smooth friction laws on every contact; "
                             f"model {model.name!r} uses {model.friction!r} (exact stick: "
                             "method dopri5 or auto)")
    return method


def check_run(*, duration: float, fs: float | None = None, transient: float = 0.0,
              rtol: float | None = None, atol: float | None = None) -> None:
    """Validate run settings (s, Hz, tolerances), raising ParameterError naming the culprit."""
    for name, value in (("rtol", rtol), ("atol", atol)):
        if value is not None and not (0 < value < 1):
            raise ParameterError(f"{name} = {value:g} must be > 0 and < 1")
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration = {duration:g} s must be > 0")
    if fs is not None and not (math.isfinite(fs) and fs > 0):
        raise ParameterError(f"fs = {fs:g} Hz must be > 0")
    if not (math.isfinite(transient) and 0 <= transient < duration):
        raise ParameterError(f"transient = {transient:g} s must be >= 0 and < duration")


def initial_state(model: Model, x0: Any = None) -> np.ndarray:
    """The state ``[q, q']`` (2n) to start from: ``x0`` checked, or at rest (zeros)."""
    n2 = 2 * model.n_dof
    if x0 is None:
        return np.zeros(n2)
    y0 = np.array(x0, dtype=np.float64).ravel()
    if y0.shape != (n2,) or not np.all(np.isfinite(y0)):
        raise ParameterError(f"x0 must be {n2} finite numbers [q ({', '.join(model.dof_names)})"
                             f", q'], got shape {np.shape(x0)}")
    return y0


def features_from_vector(feat: np.ndarray) -> dict[str, float]:
    """Engine features of contact 0 from the kernel's feature vector.

    ``stick_slip_frequency_hz`` is ``(n - 1) / (last - first)`` over the ``n`` stick
    onsets after the transient (NaN with fewer than 2); ``stick_fraction`` is the time
    in stick over the recorded time; ``rel_vel_min``/``rel_vel_max`` over the step ends.
    """
    onsets = int(feat[F_ONSETS])
    span = feat[F_LAST_ONSET] - feat[F_FIRST_ONSET]
    freq = (onsets - 1) / span if onsets >= 2 and span > 0 else float("nan")
    recorded = feat[F_RECORDED]
    return {
        "stick_slip_frequency_hz": float(freq),
        "stick_fraction": float(feat[F_STICK_TIME] / recorded) if recorded > 0 else float("nan"),
        "n_stick_phases": onsets,
        "rel_vel_min": float(feat[F_VMIN]),
        "rel_vel_max": float(feat[F_VMAX]),
    }


@dataclass(frozen=True)
class Trajectory:
    """A run's states on its output grid, without a recording or features (:func:`trajectory`).

    Attributes
    ----------
    t : ndarray (ns,)
        Output times ``k / fs`` (s).
    y : ndarray (ns, 2n)
        States ``[q, q']`` (SI: m or rad, m/s or rad/s) at ``t``.
    stick : ndarray (ns, nc) of int8
        1 where contact ``j`` is stuck (switch laws) or below its stick threshold.
    dof_names : tuple of str
        Names of the n coordinates.
    stats : dict
        ``method``, ``steps``, ``rejected_steps``, ``rodas_steps``, ``rhs_evaluations``.
    """

    t: np.ndarray
    y: np.ndarray
    stick: np.ndarray
    dof_names: tuple[str, ...]
    stats: dict[str, Any]

    @property
    def q(self) -> np.ndarray:
        """Coordinates (ns, n)."""
        return self.y[:, :len(self.dof_names)]

    @property
    def v(self) -> np.ndarray:
        """Velocities (ns, n)."""
        return self.y[:, len(self.dof_names):]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``t`` (s), ``q`` and ``v`` per coordinate (SI), ``stick`` per contact
        (0/1), and ``stats``."""
        n = len(self.dof_names)
        return {"t": self.t.tolist(),
                "q": {name: self.y[:, i].tolist() for i, name in enumerate(self.dof_names)},
                "v": {name: self.y[:, n + i].tolist()
                      for i, name in enumerate(self.dof_names)},
                "stick": self.stick.T.astype(int).tolist(),
                "stats": dict(self.stats)}


def trajectory(model: Model, *, duration: float, fs: float, x0: Any = None,
               rtol: float = RTOL, atol: float = ATOL, h_max: float | None = None,
               method: str = "auto") -> Trajectory:
    """The states of ``model`` from ``x0`` (default: at rest) on a grid of rate ``fs``.

    The same integration as :func:`simulate` (same steps, same states), without what a
    :class:`Recording` adds per sample (accelerations, forces, sensor channels) or per
    run (features, the groan frequency): for loops over many runs (fits, sweeps)
    and comparisons with ``scipy.integrate.solve_ivp``, whose ``sol.y`` it matches.

    Parameters
    ----------
    model : Model
    duration : float
        Simulated time (s).
    fs : float
        Output rate (Hz).
    x0, rtol, atol, h_max, method
        As :func:`simulate`.

    Returns
    -------
    Trajectory
    """
    run = _run(model, duration=duration, fs=fs, x0=x0, transient=0.0, rtol=rtol, atol=atol,
               h_max=h_max, method=method, full=False, transitions=False)
    t = np.arange(run.out_y.shape[0]) / float(fs)  # as a Signal's t (the kernel's to 1 ulp)
    return Trajectory(t, run.out_y, run.out_s, tuple(model.dof_names), _statistics(run))


def _run(model: Model, *, duration: float, fs: float, x0: Any, transient: float, rtol: float,
         atol: float, h_max: float | None, method: str, full: bool,
         transitions: bool) -> KernelResult:
    """Check the settings and run the kernel on a grid of rate ``fs``."""
    check_run(duration=duration, fs=fs, transient=transient, rtol=rtol, atol=atol)
    method = resolve_method(model, method)
    ns = math.floor(duration * fs + 1e-9) + 1
    outputs = Outputs(samples=ns, full=full, t_record=float(transient),
                      transitions=min(MAX_TRANSITIONS, 64 + int(duration * 20000))
                      if transitions else 0)
    return kernel.run(model_arrays(model), initial_state(model, x0), t_end=(ns - 1) / fs,
                      fs=float(fs), method=method,
                      tolerances=Tolerances(rtol, atol, float(h_max) if h_max else math.inf),
                      outputs=outputs, name=model.name)


def _statistics(run: KernelResult) -> dict[str, Any]:
    feat = run.feat
    return {"method": run.method, "steps": int(feat[F_STEPS]),
            "rejected_steps": int(feat[F_REJECTED]), "rodas_steps": int(feat[F_STIFF_STEPS]),
            "rhs_evaluations": int(feat[F_RHS])}


def simulate(model: Model, *, duration: float, fs: float, x0: Any = None,
             transient: float = 0.0, rtol: float = RTOL, atol: float = ATOL,
             h_max: float | None = None, method: str = "auto") -> Recording:
    """Simulate ``model`` from ``x0`` (default: at rest) for ``duration`` seconds.

    Parameters
    ----------
    model : Model
        E.g. ``groanlab.preset("caliper-disc-2dof")``.
    duration : float
        Simulated time (s).
    fs : float
        Output sample rate (Hz); events are located independently of it.
    x0 : array_like (2n,), optional
        Initial state ``[q, q']`` (SI). Default: all zero.
    transient : float
        Time (s) excluded from the features in ``meta["simulation"]``.
    rtol, atol : float
        Integrator tolerances.
    h_max : float, optional
        Largest integration step (s).
    method : str
        ``"auto"`` (default), ``"dopri5"``, ``"rodas5p"`` or ``"dop853"``
        (:func:`resolve_method`).
        ``meta["simulation"]`` records it and the number of Rodas5P steps.

    Returns
    -------
    Recording
        Sensor channels and ``stick`` (1 in stick) at ``fs``; ``meta``: ``model``,
        ``params``, ``friction``, ``synthetic: True``, ``conditions`` (``normal_force`` N,
        ``sliding_speed`` m/s), ``simulation`` (features, transitions, statistics).

    See Also
    --------
    trajectory : the states only (no recording, no features), for loops over many runs.
    """
    run = _run(model, duration=duration, fs=fs, x0=x0, transient=transient, rtol=rtol,
               atol=atol, h_max=h_max, method=method, full=True, transitions=True)
    feat, ev = run.feat, run.ev
    n_ev = min(int(feat[F_TRANSITIONS]), ev.shape[0])
    signals = _channels(model, run.out_y, run.out_a, run.out_r, run.out_s, float(fs),
                        METHODS[run.method][1])
    info = features_from_vector(feat)
    pad = next((s for s in signals if s.role == "pad_accel"), None)
    info.update(groan_features(info, pad, transient))
    simulation = {
        "features": info,
        "transitions": {"t": ev[:n_ev, 0].copy(), "contact": ev[:n_ev, 1].astype(int),
                        "stick_onset": ev[:n_ev, 2] > 0},
        **_statistics(run),  # method, steps, rejected_steps, rodas_steps, rhs_evaluations
        "rtol": rtol, "atol": atol, "transient_s": transient, "x0": run.y0.tolist(),
    }
    meta = {"source": f"groanlab.simulate({model.name})", "format": "simulation",
            "start_ns": None, "model": model.name, "params": dict(model.params),
            "friction": model.friction, "synthetic": True, "conditions": model.conditions(),
            "time_source": "simulation", "simulation": simulation}
    return Recording(signals, meta)


def groan_features(info: dict[str, Any], pad: Signal | None,
                   transient: float) -> dict[str, Any]:
    """The groan keys of :func:`groanlab.analysis.analyze`, with the same meaning.

    ``groan`` is the switch model's own answer (at least three stick onsets after the
    transient, the pad neither always nor never sticking; ``groan_confidence`` 1 or 0);
    without stick-slip ``stick_fraction`` is null and ``stick_fraction_reason`` says why.
    ``groan_frequency_hz``, ``level_rms_m_s2`` and ``level_rms_g`` come from the pad
    acceleration sensor after the transient (NaN for a model without one), in the
    default groan band.
    """
    fraction = info["stick_fraction"]
    groan = bool(info["n_stick_phases"] >= 3 and 0.0 < fraction < 1.0)
    out: dict[str, Any] = {"groan": groan, "groan_confidence": float(groan),
                           "groan_band_hz": list(GROAN_BAND_HZ), "stick_fraction_reason": None}
    if not groan:
        out.update(stick_fraction=None, stick_fraction_reason=(
            "slides throughout" if fraction == 0 else "sticks throughout" if fraction >= 1
            else f"{info['n_stick_phases']} stick onset(s): too few for stick-slip"))
    nan = float("nan")
    out.update(groan_frequency_hz=nan, level_rms_m_s2=nan, level_rms_g=nan)
    if pad is not None:
        x = pad.values[math.ceil(transient * pad.rate):]
        if x.size >= spectral.MIN_PSD_SAMPLES and np.any(x != x[0]):
            out.update(acceleration_features(*groan_spectrum(x, pad.rate), GROAN_BAND_HZ))
    return out


def _channels(model: Model, Y, Acc, Rf, St, fs: float, method: str) -> list[Signal]:
    """The sensors' read-outs (one matrix product for all of them) and the stick flags."""
    history = (f"simulated: {model.name} ({model.friction}), {method}",)
    sensors = list(model.sensors.items())
    weights = np.array([np.concatenate([s.q, s.v, s.a, s.force]) for _, s in sensors]).T
    offsets = np.array([s.offset for _, s in sensors])
    values = np.hstack([Y, Acc, Rf]) @ weights + offsets if sensors else np.empty((0, 0))
    signals = []
    for i, (name, s) in enumerate(sensors):
        meta = {"role": s.role} if s.role else {}
        signals.append(Signal(name, np.ascontiguousarray(values[:, i]), s.unit, fs=fs,
                              meta=meta, history=history))
    for j in range(St.shape[1]):
        name = "stick" if j == 0 else f"stick_{j}"
        meta = {"role": "stick"} if j == 0 else {}
        signals.append(Signal(name, St[:, j].astype(np.float64), "1", fs=fs,
                              meta={**meta, "contact": j}, history=history))
    return signals
