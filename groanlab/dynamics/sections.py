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

import numpy as np

from groanlab.dynamics.poincare import local_maxima
from groanlab.engine.arrays import model_arrays
from groanlab.engine.kernel import F_SECTIONS, F_STATUS, N_FEATURES, STATUS_OK, integrate
from groanlab.engine.simulate import (
    ATOL,
    MAX_STEPS,
    METHODS,
    RTOL,
    check_run,
    initial_state,
    resolve_method,
)
from groanlab.errors import GroanlabError, ParameterError
from groanlab.models.lumped import Model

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


def _sensor(model: Model, name: str | None, role: str) -> tuple[str, object]:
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


def _run(model: Model, y0: np.ndarray, duration: float, transient: float, fs: float,
         n_out: int, secn: np.ndarray, direction: int, rtol: float, atol: float):
    A = model_arrays(model)
    n, nc = model.n_dof, len(model.contacts)
    out_y, out_a = np.zeros((n_out, 2 * n)), np.zeros((n_out, n))
    out_r, out_s = np.zeros((n_out, nc)), np.zeros((n_out, nc), dtype=np.int8)
    sec = np.zeros((MAX_SECTION_POINTS if np.any(secn) else 0, 2 * n + 1))
    feat = np.zeros(N_FEATURES)
    method = METHODS[resolve_method(model)][0]
    integrate(A, y0, duration, float(fs), float(rtol), float(atol), np.inf, MAX_STEPS, method,
              float(transient), out_y, out_a, out_r, out_s, np.zeros((0, 3)), secn, 0.0,
              int(direction), sec, feat)
    if int(feat[F_STATUS]) != STATUS_OK:
        raise GroanlabError(f"simulation of model {model.name!r} failed (status "
                            f"{int(feat[F_STATUS])}): check the parameters or tolerances")
    k = min(int(feat[F_SECTIONS]), sec.shape[0])
    return out_y, out_a, out_r, sec[:k]


def section_run(model: Model, *, duration: float, transient: float = 0.0,
                section: Section | None = None, x0=None, rtol: float = RTOL,
                atol: float = ATOL) -> SectionRun:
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

    Returns
    -------
    SectionRun
    """
    check_run(duration=duration, transient=transient)
    section = section or Section()
    y0 = initial_state(model, x0)
    n = model.n_dof
    if section.kind == "crossing":
        if section.normal is None:
            secn = np.concatenate([np.zeros(n), model.contacts[0].w])
        else:
            secn = np.asarray(section.normal, dtype=float)
            if secn.shape != (2 * n,) or not np.all(np.isfinite(secn)) or not secn.any():
                raise ParameterError(f"section normal must be {2 * n} finite numbers, not all "
                                     "zero")
        name, sensor = _sensor(model, section.channel, "pad_disp")
        out_y, *_, sec = _run(model, y0, duration, transient, 1.0 / duration, 2,
                              secn, section.direction, rtol, atol)
        states = sec[:, 1:]
        values = states[:, :n] @ sensor.q + states[:, n:] @ sensor.v + sensor.offset
        return SectionRun(sec[:, 0], states, values, name, out_y[-1].copy())
    fs = section.fs or 40.0 * highest_frequency_hz(model)
    name, sensor = _sensor(model, section.channel, "rel_vel")
    n_out = math.floor(duration * fs + 1e-9) + 1
    out_y, out_a, out_r, _ = _run(model, y0, (n_out - 1) / fs, transient, fs, n_out,
                                  np.zeros(2 * n), 0, rtol, atol)
    channel = (out_y[:, :n] @ sensor.q + out_y[:, n:] @ sensor.v + out_a @ sensor.a
               + out_r @ sensor.force + sensor.offset)
    t = np.arange(n_out) / fs
    keep = t >= transient
    level = -np.inf if section.level is None else float(section.level)
    times, maxima = local_maxima(t[keep], channel[keep], level=level)
    return SectionRun(times, maxima[:, None], maxima, name, out_y[-1].copy())
