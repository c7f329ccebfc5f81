"""Poincaré sections of a model's trajectory, computed by the engine's integrator.

A :class:`Section` is either

- a hyperplane ``normal . [q, q'] = offset`` crossed in a direction, located by the
  engine on its dense output (default: ``rel_vel`` of contact 0 rising through the
  sliding speed, i.e. ``w . q' = 0`` upwards); or
- the local maxima of a channel (a sensor name, default ``rel_vel``) above a level,
  from the sampled trajectory refined by a parabola.

:func:`section_run` integrates past a transient and returns the section states, the
values of a report channel at the section (default ``pad_disp`` for hyperplanes, the
maxima themselves otherwise) and the final state (to continue a sweep from it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.dynamics.poincare import local_maxima
from groanlab.engine import kernel
from groanlab.engine.arrays import model_arrays
from groanlab.engine.ensemble import hyperplane, rel_vel_section
from groanlab.engine.kernel import ATOL, RTOL, Hyperplane, KernelResult, Outputs, Tolerances
from groanlab.engine.simulate import check_run, initial_state, resolve_method
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model, Sensor

#: Section points kept per run at most.
MAX_SECTION_POINTS = 100_000


@dataclass(frozen=True)
class Section:
    """Where to cut the trajectory.

    Parameters
    ----------
    kind : {"crossing", "maxima"}
        Hyperplane crossings or local maxima of a channel.
    channel : str, optional
        "crossing": the sensor whose value at the crossings is reported (default: the
        ``pad_disp`` role, else the first displacement-like sensor). "maxima": the sensor
        whose maxima are the section (default: the ``rel_vel`` role).
    level : float, optional
        "maxima": only maxima above it (default: none).
    normal, offset, direction : hyperplane, optional
        "crossing": ``normal . [q, q'] = offset``, crossed upwards (+1), downwards (-1) or
        both (0); default: ``w_0 . q' = 0`` upwards (``rel_vel`` rising through the
        sliding speed).
    fs : float, optional
        "maxima": sample rate (Hz); default 40 times the highest natural frequency.
    """

    kind: str = "crossing"
    channel: str | None = None
    level: float | None = None
    normal: tuple[float, ...] | None = None
    offset: float = 0.0
    direction: int = 1
    fs: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("crossing", "maxima"):
            raise ParameterError(f"section kind must be 'crossing' or 'maxima', got "
                                 f"{self.kind!r}")
        if self.direction not in (-1, 0, 1):
            raise ParameterError(f"section direction must be +1, -1 or 0, got {self.direction}")


@dataclass(frozen=True)
class SectionRun:
    """Section points of one run.

    Attributes
    ----------
    times : array (k,)
        Section times (s from the start of the run).
    states : array (k, 2n) or (k, 1)
        States ``[q, q']`` at the crossings (maxima: the maxima values, one column).
    values : array (k,)
        The report channel at the section points (SI).
    channel : str
        Name of the report channel.
    final_state : array (2n,)
        State at the end of the run.
    """

    times: np.ndarray
    states: np.ndarray
    values: np.ndarray
    channel: str
    final_state: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name, arrays as (nested) lists."""
        return {"times": self.times.tolist(), "states": self.states.tolist(),
                "values": self.values.tolist(), "channel": self.channel,
                "final_state": self.final_state.tolist()}


def _sensor(model: Model, name: str | None, role: str) -> tuple[str, Sensor]:
    if name is not None:
        try:
            return name, model.sensors[name]
        except KeyError:
            raise ParameterError(f"model {model.name!r} has no channel {name!r} (channels: "
                                 f"{', '.join(model.sensors)})") from None
    for key, sensor in model.sensors.items():
        if sensor.role == role:
            return key, sensor
    key = next(iter(model.sensors))
    return key, model.sensors[key]


def highest_frequency_hz(model: Model) -> float:
    """Highest undamped natural frequency sqrt(eig(M^-1 K)) / 2 pi of the model (Hz)."""
    Mi_K = np.linalg.solve(model.M, model.K)
    w2 = np.abs(np.linalg.eigvals(Mi_K))
    return float(np.sqrt(w2.max()) / (2 * np.pi)) if w2.size and w2.max() > 0 else 1.0


def _run(model: Model, y0: np.ndarray, *, t_end: float, transient: float, fs: float,
         samples: int, section: Hyperplane | None, tolerances: Tolerances,
         method: str, specialised: bool, full: bool = False) -> KernelResult:
    outputs = Outputs(samples=samples, full=full, t_record=float(transient),
                      section_points=MAX_SECTION_POINTS if section is not None else 0)
    return kernel.run(model_arrays(model), y0, t_end=t_end, fs=float(fs),
                      method=resolve_method(model, method), tolerances=tolerances,
                      outputs=outputs, section=section, name=model.name,
                      specialised=specialised)


def section_run(model: Model, *, duration: float, transient: float = 0.0,
                section: Section | None = None, x0=None, rtol: float = RTOL,
                atol: float = ATOL, method: str = "auto",
                specialised: bool = False) -> SectionRun:
    """Integrate ``model`` and cut the trajectory after ``transient`` with ``section``.

    Parameters
    ----------
    model : Model
    duration : float
        Total simulated time (s), transient included.
    transient : float
        Time (s) before which no section point is kept.
    section : Section, optional
        Default: ``Section()`` (rel_vel rising through the sliding speed).
    x0 : array (2n,), optional
        Initial state (default: at rest).
    rtol, atol : float
        Integrator tolerances.
    method : str
        ``"auto"`` (default), ``"dopri5"``, ``"rodas5p"`` or ``"dop853"``
        (:func:`~groanlab.engine.simulate.resolve_method`).
    specialised : bool
        Run the kernel compiled for this model's shape (for sweeps: compiled once per
        shape, faster per step; :func:`groanlab.engine.kernel.run`).

    Returns
    -------
    SectionRun
    """
    check_run(duration=duration, transient=transient, rtol=rtol, atol=atol)
    section = section or Section()
    y0 = initial_state(model, x0)
    tolerances = Tolerances(float(rtol), float(atol))
    if section.kind == "crossing":
        name, sensor = _sensor(model, section.channel, "pad_disp")
        run = _run(model, y0, t_end=duration, transient=transient, fs=1.0 / duration,
                   samples=2, section=_plane(model, section), tolerances=tolerances,
                   method=method, specialised=specialised, full=True)
        return _crossings(model, run, name, sensor)
    fs = section.fs or 40.0 * highest_frequency_hz(model)
    name, sensor = _sensor(model, section.channel, "rel_vel")
    n_out = math.floor(duration * fs + 1e-9) + 1
    run = _run(model, y0, t_end=(n_out - 1) / fs, transient=transient, fs=fs, samples=n_out,
               section=None, tolerances=tolerances, method=method, specialised=specialised,
               full=_needs_forces(sensor))
    channel = sensor_values(model, sensor, run)
    t = np.arange(n_out) / fs
    keep = t >= transient
    level = -np.inf if section.level is None else float(section.level)
    times, maxima = local_maxima(t[keep], channel[keep], level=level)
    return SectionRun(times, maxima[:, None], maxima, name, run.out_y[-1].copy())


def _plane(model: Model, section: Section) -> Hyperplane:
    """The engine's hyperplane of a ``"crossing"`` section, checked against ``model``."""
    normal = rel_vel_section(model).normal if section.normal is None else section.normal
    return hyperplane(model, Hyperplane(np.asarray(normal, dtype=float), section.offset,
                                        section.direction))


def _crossings(model: Model, run: KernelResult, name: str, sensor: Sensor) -> SectionRun:
    """The hyperplane crossings of ``run`` and the sensor's values at them."""
    n = model.n_dof
    states = run.sec[:, 1:]
    values = states[:, :n] @ sensor.q + states[:, n:] @ sensor.v + sensor.offset
    return SectionRun(run.sec[:, 0], states, values, name, run.out_y[-1].copy())


def sensor_values(model: Model, sensor: Sensor, run: KernelResult) -> np.ndarray:
    """A sensor's read-out at the output samples of ``run`` (SI of the sensor); its
    acceleration and force terms need a run with them (``Outputs(full=True)``)."""
    n = model.n_dof
    out_y = run.out_y
    values = out_y[:, :n] @ sensor.q + out_y[:, n:] @ sensor.v
    if run.out_a.shape[0]:
        values = values + run.out_a @ sensor.a + run.out_r @ sensor.force
    return values + sensor.offset


def _needs_forces(sensor: Sensor) -> bool:
    """Whether the sensor reads accelerations or contact forces (a model's sensors have
    their weights filled, :meth:`~groanlab.models.lumped.Sensor.checked`)."""
    return bool(np.any(sensor.a) or np.any(sensor.force))


@dataclass(frozen=True)
class SampledRun:
    """One run's section channel on the grid ``k / fs`` and its hyperplane crossings, from
    one integration (:func:`sampled_run`).

    Attributes
    ----------
    t : array (ns,)
        Sample times ``k / fs`` (s from the start of the run).
    samples : array (ns,)
        The section's channel at ``t`` (SI).
    crossings : SectionRun
        The hyperplane crossings over the run and the channel's values at them (no
        points for a ``"maxima"`` section) and the state at the last sample.
    """

    t: np.ndarray
    samples: np.ndarray
    crossings: SectionRun

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``t`` (s), ``samples`` (SI), ``crossings`` (:class:`SectionRun`)."""
        return {"t": self.t.tolist(), "samples": self.samples.tolist(),
                "crossings": self.crossings.to_dict()}


def sampled_run(model: Model, *, duration: float, fs: float, section: Section, x0=None,
                rtol: float = RTOL, atol: float = ATOL) -> SampledRun:
    """Integrate ``model`` from ``x0`` over the grid ``k / fs`` of ``duration`` seconds,
    recording the section's channel and, for a ``"crossing"`` section, its crossings in
    the same integration.

    The run ends at the grid's last sample, ``floor(duration fs) / fs``, as a
    :func:`~groanlab.engine.simulate.trajectory` of the same ``duration`` and ``fs``
    does (same steps, same states). The channel: ``section.channel``, else the
    ``pad_disp`` role (crossings) or the ``rel_vel`` role (maxima), else the first sensor.

    Parameters
    ----------
    duration : float
        Length of the run (s).
    fs : float
        Sample rate of the channel (Hz).
    section : Section
    x0, rtol, atol
        As :func:`section_run`.

    Returns
    -------
    SampledRun
    """
    check_run(duration=duration, fs=fs, rtol=rtol, atol=atol)
    crossing = section.kind == "crossing"
    name, sensor = _sensor(model, section.channel, "pad_disp" if crossing else "rel_vel")
    ns = math.floor(duration * fs + 1e-9) + 1
    run = _run(model, initial_state(model, x0), t_end=(ns - 1) / fs, transient=0.0,
               fs=float(fs), samples=ns, section=_plane(model, section) if crossing else None,
               tolerances=Tolerances(float(rtol), float(atol)), method="auto",
               specialised=False, full=_needs_forces(sensor))
    return SampledRun(np.arange(ns) / float(fs), sensor_values(model, sensor, run),
                      _crossings(model, run, name, sensor))
