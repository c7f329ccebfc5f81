"""Parallel ensembles (features and section points, not traces) over parameter values.

``simulate_ensemble(model, param=, values=, ...)`` runs one simulation per value in
parallel over the cores (threads; the kernel releases the GIL) and returns the engine
features and the located crossings (time, state) of a :class:`Hyperplane`
``normal . y = offset`` of the state ``y = [q, q']`` of each run, so 1000 runs fit in
memory. The default section is the upward crossing of ``rel_vel`` (contact 0) through
its drive value ``v_drive`` (``w . q' = 0`` rising), i.e. once per stick-slip cycle of a
period-1 orbit. One run's section points: :func:`groanlab.dynamics.sections.section_run`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from groanlab._util.jsonable import to_jsonable
from groanlab.engine import kernel
from groanlab.engine.arrays import ModelArrays, model_arrays
from groanlab.engine.kernel import (
    ATOL,
    F_SECTIONS,
    RTOL,
    SPECIALISE_FROM,
    Hyperplane,
    KernelResult,
    Outputs,
    Tolerances,
)
from groanlab.engine.simulate import (
    check_run,
    features_from_vector,
    initial_state,
    resolve_method,
)
from groanlab.errors import ParameterError
from groanlab.models.lumped import Model

__all__ = ["Ensemble", "Hyperplane", "rel_vel_section", "simulate_ensemble"]


@dataclass(frozen=True)
class Ensemble:
    """Features and section points of the runs of :func:`simulate_ensemble`.

    Attributes
    ----------
    param : str or None
        The varied parameter (None: every run is the base model).
    values : list
        Its value per run (the parameter's unit, as the model takes it).
    features : dict of str to ndarray (runs,)
        The engine features per run (:func:`~groanlab.engine.simulate.features_from_vector`:
        ``stick_slip_frequency_hz`` Hz, ``stick_fraction``, ``n_stick_phases``,
        ``rel_vel_min``/``rel_vel_max`` m/s or rad/s), over the time after the transient.
    sections : list of ndarray (k_i, 1 + 2n)
        Section points per run after the transient: time (s), state ``[q, q']`` (SI);
        at most ``max_points`` each.
    n_crossings : ndarray (runs,) of int64
        Section crossings per run after the transient (all of them, kept or not).
    section : Hyperplane
        The section.
    """

    param: str | None
    values: list
    features: dict[str, np.ndarray]
    sections: list[np.ndarray]
    n_crossings: np.ndarray
    section: Hyperplane

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``param``, ``values``, ``features`` (name -> list over runs; NaN
        null), ``sections`` (per run, rows ``[t, *state]``), ``n_crossings``,
        ``section``."""
        return {"param": self.param, "values": to_jsonable(self.values),
                "features": to_jsonable(self.features),
                "sections": to_jsonable(self.sections),
                "n_crossings": self.n_crossings.tolist(), "section": self.section.to_dict()}


def rel_vel_section(model: Model, *, contact: int = 0, direction: int = 1) -> Hyperplane:
    """Crossings of ``rel_vel`` of ``contact`` through its drive value (``w . q' = 0``)."""
    if not model.contacts:
        raise ParameterError(f"model {model.name!r} has no contact for the default section")
    n = model.n_dof
    normal = np.zeros(2 * n)
    normal[n:] = model.contacts[contact].w
    return Hyperplane(normal, 0.0, direction)


def hyperplane(model: Model, section: Hyperplane | Mapping[str, Any] | None) -> Hyperplane:
    """``section`` checked against ``model`` (a mapping ``{"normal": [...], "offset": 0.0,
    "direction": 1}`` read as one); None: :func:`rel_vel_section`."""
    if section is None:
        return rel_vel_section(model)
    if isinstance(section, Mapping):
        section = Hyperplane(np.asarray(section["normal"], dtype=float),
                             float(section.get("offset", 0.0)),
                             int(section.get("direction", 1)))
    normal = np.asarray(section.normal, dtype=np.float64)
    if normal.shape != (2 * model.n_dof,) or not np.all(np.isfinite(normal)) \
            or not normal.any():
        raise ParameterError(f"section normal must be {2 * model.n_dof} finite numbers, "
                             "not all zero")
    if section.direction not in (-1, 0, 1):
        raise ParameterError("section direction must be -1, 0 or +1")
    return Hyperplane(normal, float(section.offset), int(section.direction))


def _run_all(arrays: Sequence[ModelArrays], y0: np.ndarray, *, t_end: float, method: str,
             tolerances: Tolerances, outputs: Outputs, section: Hyperplane,
             names: Sequence[str]) -> list[KernelResult]:
    """:func:`~groanlab.engine.kernel.run` once per model on a pool of threads.

    ``numba.get_num_threads()`` threads (``NUMBA_NUM_THREADS``; the kernel releases the
    GIL); from :data:`~groanlab.engine.kernel.SPECIALISE_FROM` runs on, each calls the
    kernel compiled for this model shape.
    """
    specialised = len(arrays) >= SPECIALISE_FROM
    if specialised:  # compiled (or loaded) once, before the threads start
        kernel.prepare_specialised(arrays[0])

    def one(r: int) -> KernelResult:
        return kernel.run(arrays[r], y0[r], t_end=t_end, fs=1.0, method=method,
                          tolerances=tolerances, outputs=outputs, section=section,
                          name=names[r], specialised=specialised)

    threads = max(1, min(numba.get_num_threads(), len(arrays)))
    if threads == 1:
        return [one(r) for r in range(len(arrays))]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(one, range(len(arrays))))


def _change(param: str, value: Any) -> dict[str, Any]:
    """The keyword arguments of ``Model.with_params`` that set one parameter."""
    return {param: float(value)}


def simulate_ensemble(model: Model, *, param: str | None, values: Sequence[Any],
                      duration: float, transient: float = 0.0,
                      section: Hyperplane | Mapping[str, Any] | None = None, x0: Any = None,
                      max_points: int = 1000, rtol: float = RTOL,
                      atol: float = ATOL, method: str = "auto") -> Ensemble:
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
    section : Hyperplane or mapping, optional
        ``{"normal": [...], "offset": 0.0, "direction": 1}``; default
        :func:`rel_vel_section`.
    x0 : array_like, optional
        Initial state (default at rest).
    max_points : int
        Section points kept per run (later ones are counted, not stored).
    rtol, atol : float
        Integrator tolerances.
    method : str
        ``"auto"``, ``"dopri5"``, ``"rodas5p"`` or ``"dop853"``
        (:func:`~groanlab.engine.simulate.resolve_method`).

    Returns
    -------
    Ensemble
        Features, section points and crossing counts per run.
    """
    check_run(duration=duration, transient=transient, rtol=rtol, atol=atol)
    models = [model if param is None else model.with_params(**_change(param, v))
              for v in values]
    if not models:
        raise ParameterError("ensemble: no parameter values")
    plane = hyperplane(model, section)
    arrays = [model_arrays(m) for m in models]
    y0 = np.stack([initial_state(m, x0) for m in models])
    outputs = Outputs(section_points=max(int(max_points), 1), t_record=float(transient))
    runs = _run_all(arrays, y0, t_end=float(duration), method=resolve_method(model, method),
                    tolerances=Tolerances(float(rtol), float(atol)), outputs=outputs,
                    section=plane, names=[m.name for m in models])
    per_run = [features_from_vector(r.feat) for r in runs]
    return Ensemble(param, list(values),
                    {k: np.array([p[k] for p in per_run]) for k in per_run[0]},
                    [r.sec for r in runs],
                    np.array([int(r.feat[F_SECTIONS]) for r in runs], dtype=np.int64), plane)
