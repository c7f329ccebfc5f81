"""Poincaré sections and parallel ensembles (features, not traces) over parameter values.

``simulate_sections(model, duration=, transient=)`` returns the located crossings
(time, state) of a hyperplane ``normal . y = offset`` in state space ``y = [q, q']`` in a
direction; the default section is the upward crossing of ``rel_vel`` (contact 0)
through its drive value ``v_drive`` (``w . q' = 0`` rising), i.e. once per stick-slip
cycle of a period-1 orbit. ``simulate_ensemble(model, param=, values=, ...)`` runs one
simulation per value in parallel over the cores (threads; the kernel releases the GIL)
and returns the engine features and section points of each run, so 1000 runs fit in
memory.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from groanlab.engine.arrays import ModelArrays, model_arrays
from groanlab.engine.kernel import F_SECTIONS, F_STATUS, N_FEATURES, integrate_shaped, shape_of
from groanlab.engine.simulate import (
    ATOL,
    MAX_STEPS,
    METHODS,
    RTOL,
    _check_status,
    check_run,
    features_from_vector,
    initial_state,
    resolve_method,
)
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model


@dataclass(frozen=True)
class Section:
    """Hyperplane ``normal . y = offset`` in the state ``y = [q, q']``, crossed in ``direction``.

    ``direction``: +1 upward (``normal . y`` increasing), -1 downward, 0 both.
    """

    normal: np.ndarray
    offset: float = 0.0
    direction: int = 1


def rel_vel_section(model: Model, *, contact: int = 0, direction: int = 1) -> Section:
    """Crossings of ``rel_vel`` of ``contact`` through its drive value (``w . q' = 0``)."""
    if not model.contacts:
        raise ParameterError(f"model {model.name!r} has no contact for the default section")
    n = model.n_dof
    normal = np.zeros(2 * n)
    normal[n:] = model.contacts[contact].w
    return Section(normal, 0.0, direction)


def _section(model: Model, section: Section | Mapping[str, Any] | None) -> Section:
    if section is None:
        return rel_vel_section(model)
    if isinstance(section, Mapping):
        section = Section(np.asarray(section["normal"], dtype=float),
                          float(section.get("offset", 0.0)), int(section.get("direction", 1)))
    normal = np.asarray(section.normal, dtype=np.float64)
    if normal.shape != (2 * model.n_dof,) or not np.all(np.isfinite(normal)):
        raise ParameterError(f"section normal must be {2 * model.n_dof} finite numbers")
    if section.direction not in (-1, 0, 1):
        raise ParameterError("section direction must be -1, 0 or +1")
    return Section(normal, float(section.offset), int(section.direction))


def simulate_sections(model: Model, *, duration: float, transient: float = 0.0,
                      section: Section | Mapping[str, Any] | None = None, x0: Any = None,
                      max_points: int = 100_000, rtol: float = RTOL,
                      atol: float = ATOL, method: str = "auto") -> dict[str, Any]:
    """Section crossings after ``transient`` of one run of ``duration`` seconds.

    Parameters
    ----------
    model : Model
    duration, transient : float
        Simulated time and the initial part skipped (s).
    section : Section or mapping, optional
        ``{"normal": [...], "offset": 0.0, "direction": 1}``; default
        :func:`rel_vel_section`.
    x0 : array_like, optional
        Initial state (default at rest).
    max_points : int
        Crossings kept (later ones are counted, not stored).
    rtol, atol : float
        Integrator tolerances.
    method : str
        ``"auto"``, ``"dopri5"`` or ``"rodas5p"``
        (:func:`~groanlab.engine.simulate.resolve_method`).

    Returns
    -------
    dict
        ``t`` (k,) crossing times (s), ``states`` (k, 2n), ``n_crossings`` (all, also those
        not stored), ``features`` (as ``simulate``'s), ``dof_names``.
    """
    result = simulate_ensemble(model, param=None, values=[None], duration=duration,
                               transient=transient, section=section, x0=x0,
                               max_points=max_points, rtol=rtol, atol=atol, method=method)
    pts = result["sections"][0]
    return {"t": pts[:, 0], "states": pts[:, 1:], "n_crossings": result["n_crossings"][0],
            "features": {k: v[0] for k, v in result["features"].items()},
            "dof_names": list(model.dof_names)}


def _run_all(arrays: Sequence[ModelArrays], y0: np.ndarray, t_end: float, rtol: float,
             atol: float, method: int, t_record: float, sec: Section, secs: np.ndarray,
             feats: np.ndarray) -> None:
    """Run the kernel once per model on a pool of threads (the kernel releases the GIL).

    ``numba.get_num_threads()`` threads (``NUMBA_NUM_THREADS``), each calling the kernel
    specialised for this model shape (:func:`~groanlab.engine.kernel.shape_of`).
    """
    n2, nc = y0.shape[1], arrays[0].W.shape[0]
    shape = shape_of(n2, nc)
    no_y, no_a = np.zeros((0, n2)), np.zeros((0, n2 // 2))
    no_r, no_s, no_ev = np.zeros((0, nc)), np.zeros((0, nc), dtype=np.int8), np.zeros((0, 3))

    def run(r: int) -> None:
        integrate_shaped(arrays[r], y0[r], t_end, 1.0, rtol, atol, np.inf, MAX_STEPS, method,
                         t_record, no_y, no_a, no_r, no_s, no_ev, sec.normal, sec.offset,
                         sec.direction, secs[r], feats[r], *shape)

    threads = max(1, min(numba.get_num_threads(), len(arrays)))
    if threads == 1:
        for r in range(len(arrays)):
            run(r)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for _ in pool.map(run, range(len(arrays))):
            pass


def simulate_ensemble(model: Model, *, param: str | None, values: Sequence[Any],
                      duration: float, transient: float = 0.0,
                      section: Section | Mapping[str, Any] | None = None, x0: Any = None,
                      max_points: int = 1000, rtol: float = RTOL,
                      atol: float = ATOL, method: str = "auto") -> dict[str, Any]:
    """One run per value of ``param``, in parallel; features and section points per run.

    Parameters
    ----------
    model : Model
        The base model; run ``i`` uses ``model.with_params(**{param: values[i]})``.
    param : str or None
        Parameter to vary (None: ``values`` is ignored and every run is ``model``).
    values : sequence
        Parameter values (or ``None`` entries with ``param=None``).
    duration, transient : float
        Simulated time and the part excluded from features and sections (s).
    section, x0, max_points, rtol, atol, method
        As :func:`simulate_sections` (``max_points`` per run).

    Returns
    -------
    dict
        ``param``, ``values``, ``features`` (name -> array over runs: stick-slip
        frequency, stick fraction, number of stick phases, rel_vel extrema),
        ``sections`` (list of (k_i, 1 + 2n) arrays: time, state), ``n_crossings``.
    """
    check_run(duration=duration, transient=transient, rtol=rtol, atol=atol)
    models = [model if param is None else model.with_params(**{param: float(v)})
              for v in values]
    if not models:
        raise ParameterError("ensemble: no parameter values")
    sec = _section(model, section)
    arrays = [model_arrays(m) for m in models]
    y0 = np.stack([initial_state(m, x0) for m in models])
    secs = np.zeros((len(models), max(int(max_points), 1), 1 + 2 * model.n_dof))
    feats = np.zeros((len(models), N_FEATURES))
    code = METHODS[resolve_method(model, method)][0]
    _run_all(arrays, y0, float(duration), float(rtol), float(atol), code, float(transient), sec,
             secs, feats)
    for m, f in zip(models, feats):
        if f[F_STATUS] != 0:
            _check_status(m, f)
    per_run = [features_from_vector(f) for f in feats]
    counts = feats[:, F_SECTIONS].astype(np.int64)
    return {
        "param": param,
        "values": list(values),
        "features": {k: np.array([p[k] for p in per_run]) for k in per_run[0]},
        "sections": [secs[i, :min(c, secs.shape[1])] for i, c in enumerate(counts)],
        "n_crossings": counts,
    }
