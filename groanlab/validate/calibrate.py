"""Calibration: adjust chosen model parameters within bounds until the features match.

:func:`fit` minimises the weighted feature residuals

``r_i(θ) = (F_i(model(θ)) - F_i(measured)) / σ_i``

over the parameters θ within their bounds, where F are the analysis features of
:data:`FIT_FEATURES` (stick-slip frequency, stick fraction, mean stick and slip
durations, RMS of each analysed acceleration) and σ_i the standard
error of feature i over segments of the recording (floored at
``FEATURE_REL_FLOOR · |F_i|``). Stick-slip features are piecewise in θ (they move in
sample steps), so the search has two stages: a coarse global stage (a scrambled Sobol
sample of the box, evaluated in parallel) and a local polish
(:func:`scipy.optimize.least_squares`, trust-region reflective, finite differences with
a step wider than the sample quantisation).

Uncertainty and identifiability come from the central-difference Jacobian ``J`` at the
optimum: ``cov(θ) = (JᵀJ)⁻¹`` (residuals are in units of σ), and the singular values of
the log-scaled sensitivity matrix ``S = J · diag(θ)``. A singular value below
``IDENTIFIABILITY_RCOND`` × the largest marks a direction the data cannot see; the
parameters that make up that direction are flagged. With Coulomb friction and
high-passed accelerations, for instance, only ``mu_s - mu_k`` is identifiable: fit the
combination ``delta_mu`` (see :data:`COMBINATIONS`) at fixed ``mu_k``.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from scipy.optimize import least_squares
from scipy.stats import qmc

from groanlab.atomic import atomic_open
from groanlab.errors import GroanlabError, ParameterError
from groanlab.parallel import parallel_map
from groanlab.validate import metrics as mx
from groanlab.validate.alongside import build_model, measurement
from groanlab.validate.compare import Alongside, alongside, analyse, run_alongside
from groanlab.validate.observe import Observation
from groanlab.validate.sensor import SENSOR_ROLES
from groanlab.validate.spec import ValidationSpec

#: Features compared by the fit (keys of the analysis features), plus accel RMS per role.
FIT_FEATURES: tuple[str, ...] = ("stick_slip_frequency_hz", "stick_fraction", "mean_stick_s",
                                 "mean_slip_s")
#: Relative floor of a feature's σ (the analysis resolves times to a sample or so).
FEATURE_REL_FLOOR = 0.005
#: Residual given to a feature the model does not produce (no stick-slip at all).
MISSING_RESIDUAL = 1e3
#: Relative singular value below which a parameter direction counts as unidentifiable.
IDENTIFIABILITY_RCOND = 0.05
#: Finite-difference step of the local stage, as a fraction of each parameter's range.
DIFF_STEP = 0.01
#: Central-difference step of the Jacobian at the optimum, relative to the value.
JACOBIAN_STEP = 0.02

#: Fit names that are combinations: name -> law -> (target, base); the value v sets
#: ``target = base + v`` with ``base`` held at its value.
COMBINATIONS: dict[str, dict[str, tuple[str, str]]] = {
    "delta_mu": {"coulomb": ("mu_s", "mu_k"), "stribeck": ("mu_H", "mu_G")},
}


@dataclass(frozen=True)
class FitParameter:
    """A parameter to fit: name (model parameter or combination) and bounds."""

    name: str
    lower: float
    upper: float
    start: float | None = None


def parse_fit(items: Sequence[str]) -> list[FitParameter]:
    """``["k1=5000:20000", "delta_mu=0.05:0.5:0.2"]`` -> parameters (optional start)."""
    out = []
    for item in items:
        name, sep, spec = item.partition("=")
        parts = spec.split(":")
        if not sep or not name.strip() or len(parts) not in (2, 3):
            raise GroanlabError(f"--fit expects NAME=LOW:HIGH[:START], got {item!r}")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise GroanlabError(f"--fit {name}: bounds must be numbers, got {spec!r}") from None
        if not all(math.isfinite(v) for v in values) or not values[0] < values[1]:
            raise GroanlabError(f"--fit {name}: need finite LOW < HIGH, got {spec!r}")
        start = values[2] if len(values) == 3 else None
        out.append(FitParameter(name.strip(), values[0], values[1], start))
    if len({p.name for p in out}) != len(out):
        raise GroanlabError("--fit: a parameter is named twice")
    return out


def physical_params(values: Mapping[str, float], base: Mapping[str, float],
                    friction: str) -> dict[str, float]:
    """Model parameters for fitted ``values``, combinations resolved against ``base``.

    A combination's reference parameter takes its fitted value when it is fitted too
    (``delta_mu`` with ``mu_k``: ``mu_s = mu_k + delta_mu`` for the trial's ``mu_k``).
    """
    out = {name: float(v) for name, v in values.items() if name not in COMBINATIONS}
    for name, value in values.items():
        combo = COMBINATIONS.get(name)
        if combo is not None:
            target, ref = combo[friction]
            out[target] = out.get(ref, float(base[ref])) + float(value)
    return out


def _check_names(params: Sequence[FitParameter], model_params: Mapping[str, float],
                 friction: str) -> dict[str, float]:
    """Start values of the fitted names (errors name the unknown one)."""
    starts = {}
    for p in params:
        if p.name in COMBINATIONS:
            laws = COMBINATIONS[p.name]
            if friction not in laws:
                raise ParameterError(f"--fit {p.name}: only for friction laws "
                                     f"{', '.join(laws)}, not {friction}")
            target, ref = laws[friction]
            current = model_params[target] - model_params[ref]
        elif p.name in model_params:
            current = model_params[p.name]
        else:
            raise ParameterError(f"--fit {p.name}: unknown parameter (known: "
                                 f"{', '.join([*model_params, *COMBINATIONS])})")
        start = current if p.start is None else p.start
        if not p.lower <= start <= p.upper:
            raise ParameterError(f"--fit {p.name}: start {start:g} lies outside "
                                 f"{p.lower:g}..{p.upper:g}")
        starts[p.name] = start
    return starts


def feature_vector(obs: Observation, roles: Sequence[str]) -> np.ndarray:
    """The fitted features of an observation, in :data:`FIT_FEATURES` order + RMS."""
    values = [obs.features.get(k) for k in FIT_FEATURES]
    values += [mx.rms(obs.accel[r]) for r in roles]
    return np.array([math.nan if v is None else float(v) for v in values])


def feature_sigma(whole: np.ndarray, segments: Sequence[np.ndarray]) -> np.ndarray:
    """σ of each feature: standard error over segments, floored relative to the value."""
    spread = np.array([mx.standard_error([s[i] for s in segments])
                       for i in range(whole.size)])
    floor = FEATURE_REL_FLOOR * np.abs(whole) + 1e-12
    return np.where(np.isfinite(spread), np.maximum(spread, floor), floor)


@dataclass(frozen=True)
class _Problem:
    """Everything a trial needs; picklable, so trials can run in worker processes."""

    spec: ValidationSpec
    how: Alongside
    base_params: dict[str, float]
    friction: str
    names: tuple[str, ...]
    target: np.ndarray
    sigma: np.ndarray
    roles: tuple[str, ...]


def _residuals(theta: np.ndarray, problem: _Problem) -> np.ndarray:
    values = dict(zip(problem.names, theta, strict=True))
    params = physical_params(values, problem.base_params, problem.friction)
    try:
        _, sim_rec = run_alongside(problem.spec, problem.how, params=params)
        model = feature_vector(analyse(sim_rec, problem.spec), problem.roles)
    except ParameterError:
        return np.full(problem.target.size, MISSING_RESIDUAL)
    r = (model - problem.target) / problem.sigma
    return np.where(np.isfinite(r), r, MISSING_RESIDUAL)


def _jacobian(theta: np.ndarray, problem: _Problem, lower: np.ndarray,
              upper: np.ndarray) -> np.ndarray:
    cols = []
    for i in range(theta.size):
        h = JACOBIAN_STEP * max(abs(theta[i]), 1e-3 * (upper[i] - lower[i]))
        hi, lo = theta.copy(), theta.copy()
        hi[i], lo[i] = min(theta[i] + h, upper[i]), max(theta[i] - h, lower[i])
        cols.append((_residuals(hi, problem) - _residuals(lo, problem)) / (hi[i] - lo[i]))
    return np.column_stack(cols)


def identifiability(jac: np.ndarray, theta: np.ndarray, names: Sequence[str]
                    ) -> dict[str, Any]:
    """Uncertainties and unidentifiable parameters from the Jacobian of the residuals.

    Parameters
    ----------
    jac : ndarray (n_residuals, n_params)
        d r / d θ with residuals in units of σ.
    theta : ndarray
        Parameter values.
    names : sequence of str
        Parameter names.

    Returns
    -------
    dict
        ``uncertainty`` (name -> 1-σ, inf when unidentifiable), ``singular_values`` of
        the log-scaled sensitivity ``J diag(θ)`` (largest first), ``condition_number``,
        ``non_identifiable`` (names).
    """
    scaled = jac * np.where(theta != 0, np.abs(theta), 1.0)
    _, s, vt = np.linalg.svd(scaled, full_matrices=False)
    s_max = s[0] if s.size and s[0] > 0 else 0.0
    flagged: set[str] = set()
    for k, sv in enumerate(s):
        if s_max == 0 or sv < IDENTIFIABILITY_RCOND * s_max:
            flagged |= {names[j] for j in range(len(names)) if abs(vt[k, j]) > 0.3}
    cov = np.linalg.pinv(jac.T @ jac)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return {"uncertainty": {n: (math.inf if n in flagged else float(v))
                            for n, v in zip(names, std, strict=True)},
            "singular_values": s.tolist(),
            "condition_number": float(s_max / s[-1]) if s.size and s[-1] > 0 else math.inf,
            "non_identifiable": sorted(flagged)}


def _global_stage(problem: _Problem, lower: np.ndarray, upper: np.ndarray,
                  start: np.ndarray, n_points: int, *, scheduler: Any, workers: int | None,
                  progress: str | None) -> tuple[np.ndarray, int]:
    if n_points <= 0:
        return start, 0
    sobol = qmc.Sobol(d=start.size, scramble=True, seed=0)
    points = qmc.scale(sobol.random(2 ** math.ceil(math.log2(n_points))), lower, upper)
    trials = [start, *points]
    residuals = parallel_map(functools.partial(_residuals, problem=problem), trials,
                             scheduler=scheduler, workers=workers, progress=progress)
    costs = [float(np.sum(r * r)) for r in residuals]
    return np.asarray(trials[int(np.argmin(costs))], dtype=float), len(trials)


def fit(spec: ValidationSpec, params: Sequence[FitParameter], *,
        recording: str | Path | None = None, global_points: int | None = None,
        scheduler: Any = None, workers: int | None = None,
        progress: str | None = "fit") -> dict[str, Any]:
    """Fit ``params`` of the spec's model to the recording's features.

    Parameters
    ----------
    spec : ValidationSpec
        Model, conditions and analysis settings (its ``[model.params]`` give the start).
    params : sequence of FitParameter
        Names (model parameters or :data:`COMBINATIONS`) and bounds.
    recording : path, optional
        The recording (default: the spec's single recording).
    global_points : int, optional
        Size of the coarse global sample (default ``8 × len(params)``; 0 skips it).
    scheduler, workers, progress
        Where the global stage runs (see :func:`groanlab.parallel.parallel_map`).

    Returns
    -------
    dict
        ``params`` (name -> value, uncertainty, start, bounds, identifiable),
        ``model_params`` (the physical parameters to set), ``identifiability``,
        ``cost``, ``evaluations``, ``features`` (measured, model, sigma), ``spec``
        (the spec with the fitted values, for :func:`write_fitted_spec`).
    """
    if not params:
        raise GroanlabError("nothing to fit: give --fit NAME=LOW:HIGH")
    unconditioned = build_model(spec.model, {})  # bad names fail before any reading
    _check_names(params, unconditioned.params, unconditioned.friction)
    if recording is None:
        paths = spec.recording_paths()
        if len(paths) != 1:
            raise GroanlabError(f"fit needs one recording, the spec names {len(paths)}")
        recording = paths[0]
    meas_rec = measurement(spec, recording)
    how = alongside(spec, meas_rec)
    model = build_model(spec.model, how.conditions)
    starts = _check_names(params, model.params, model.friction)
    roles = tuple(r for r in SENSOR_ROLES if r in meas_rec.roles)
    meas = analyse(meas_rec, spec)
    target = feature_vector(meas, roles)
    if not np.isfinite(target[: len(FIT_FEATURES)]).all():
        raise GroanlabError(f"{recording}: the recording shows no stick-slip to fit "
                            "(stick-slip features are missing)")
    segs = [feature_vector(analyse(meas_rec, spec, t_from=a, t_to=b), roles)
            for a, b in mx.segment_bounds(meas_rec.t_start, meas_rec.t_end, spec.segments)]
    problem = _Problem(spec, how, dict(model.params), model.friction,
                       tuple(p.name for p in params), target, feature_sigma(target, segs),
                       roles)
    lower = np.array([p.lower for p in params])
    upper = np.array([p.upper for p in params])
    start = np.array([starts[p.name] for p in params])
    n_global = 8 * len(params) if global_points is None else int(global_points)
    best, n_evals = _global_stage(problem, lower, upper, start, n_global,
                                  scheduler=scheduler, workers=workers, progress=progress)
    span = upper - lower
    local = least_squares(lambda u: _residuals(lower + u * span, problem),
                          (best - lower) / span, bounds=(0.0, 1.0), diff_step=DIFF_STEP,
                          method="trf", x_scale=1.0, max_nfev=40 * len(params))
    theta = lower + local.x * span
    jac = _jacobian(theta, problem, lower, upper)
    ident = identifiability(jac, theta, problem.names)
    final = _residuals(theta, problem)
    values = dict(zip(problem.names, theta.tolist(), strict=True))
    fitted = physical_params(values, problem.base_params, problem.friction)
    model_feats = target + final * problem.sigma
    return {
        "params": {p.name: {"value": values[p.name], "uncertainty": ident["uncertainty"][p.name],
                            "start": starts[p.name], "lower": p.lower, "upper": p.upper,
                            "identifiable": p.name not in ident["non_identifiable"],
                            "at_bound": bool(np.isclose(values[p.name], p.lower)
                                             or np.isclose(values[p.name], p.upper))}
                   for p in params},
        "model_params": fitted,
        "identifiability": {k: v for k, v in ident.items() if k != "uncertainty"},
        "cost": float(np.sum(final * final)),
        "evaluations": n_evals + int(local.nfev) + 2 * len(params) + 1,
        "features": {"names": [*FIT_FEATURES, *(f"rms_{r}" for r in roles)],
                     "measured": target.tolist(), "model": model_feats.tolist(),
                     "sigma": problem.sigma.tolist()},
        "recording": str(recording),
        "model": {"name": model.name, "friction": model.friction},
        "spec": spec.with_params(fitted),
    }


def _relative(path: str | Path, folder: Path) -> str:
    return os.path.relpath(Path(path).resolve(), folder.resolve())


def write_fitted_spec(spec: ValidationSpec, path: str | Path) -> Path:
    """Write ``spec`` (e.g. ``fit(...)["spec"]``) as a TOML spec file, atomically.

    Paths are rewritten relative to the new file's folder, so the written spec validates
    wherever it is put.
    """
    path = Path(path)
    folder = path.parent
    raw: dict[str, Any] = {k: v for k, v in spec.raw.items()}
    raw["recording"] = [_relative(r, folder) for r in spec.recordings]
    if len(raw["recording"]) == 1:
        raw["recording"] = raw["recording"][0]
    model = dict(raw.get("model", {}))
    if spec.model.file is not None:
        model["file"] = _relative(spec.model.file, folder)
    model["params"] = dict(spec.model.params)
    raw["model"] = model
    outputs = {k: _relative(v, folder) for k, v in
               (("rrd", spec.rrd), ("report", spec.report), ("results", spec.results))
               if v is not None}
    raw.pop("outputs", None)
    if outputs:
        raw["outputs"] = outputs
    with atomic_open(path, "wb") as fh:
        tomli_w.dump(raw, fh)
    return path
