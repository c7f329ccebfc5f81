"""Calibration: adjust chosen model parameters within bounds until the metrics agree.

:func:`fit` minimises the cost ``sum_i (d_i(θ) / tol_i)²`` over exactly the metrics the
spec (or ``--metrics``) chooses, ``d_i`` the signed deviation of metric i
(:func:`~groanlab.validate.compare.signed_deviation`) and ``tol_i`` its tolerance: a
cost of about the number of metrics means "at the tolerances". The measured side is
analysed once; each evaluation simulates the model's sensors, conditions them as the
measurement (:mod:`groanlab.validate.conditioning`) and scores them.

Stick-slip metrics are piecewise in θ (they move in sample steps) and the cost surface
can have several valleys, so the search is a multi-start
(:mod:`groanlab.validate.search`): a scrambled Sobol sample of the log-parameter box
(evaluated in parallel), then a local search from each of the ``N_STARTS`` best
distinct points, along the valley of :data:`GUIDE_METRIC` (:mod:`groanlab.validate.valley`)
when it is chosen; the lowest end wins. When another start ends about as low elsewhere
the optimum is reported not unique.

Uncertainty (:mod:`groanlab.validate.profile`): along each parameter through the
optimum (a profile: the others kept on the stick-slip frequency's valley,
:mod:`groanlab.validate.slices`; a slice with the others held, widened for their
correlation in the Jacobian, without that metric), the metrics are evaluated on the
recording's segments; the spread of the minimum over a bootstrap of the segments and
the metrics is the 1-σ interval. A parameter whose
profile is flat, or whose Jacobian direction the data do not see (singular values of
``J diag(θ)``, :func:`identifiability`), is reported not identifiable and not counted
as fitted; so is every parameter when a slice is no bowl around the optimum (a metric
jumping next to it: :func:`~groanlab.validate.profile.uncertainties`). Bounds that are
hit are flagged.
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from groanlab._util.atomic import atomic_open
from groanlab.errors import GroanlabError, GroanlabWarning, ParameterError
from groanlab.recording import Recording
from groanlab.validate import metrics as mx
from groanlab.validate.alongside import build_model, measurement
from groanlab.validate.compare import (
    Alongside,
    alongside,
    analyse,
    metric_values,
    not_applicable,
    psd_band,
    run_alongside,
    signed_deviation,
)
from groanlab.validate.conditioning import condition
from groanlab.validate.fitrate import decimated, decimation_factor
from groanlab.validate.fitresult import FitResult, FittedParameter
from groanlab.validate.observe import Observation
from groanlab.validate.profile import (
    COMBINATION_RISE,
    SLICE_SPAN,
    Slice,
    end_rise,
    identifiability,
    is_rough,
    uncertainties,
    weakest_direction,
)
from groanlab.validate.search import (
    Box,
    Evaluations,
    lowest_point,
    multi_start,
    not_unique,
    polish,
)
from groanlab.validate.slices import (
    neighbour_jacobian,
    onto_profile,
    run_slices,
    slice_points,
)
from groanlab.validate.spec import ValidationSpec
from groanlab.validate.valley import MIN_GAIN

#: Residual given to a metric the model cannot produce (no stick-slip at all).
MISSING_RESIDUAL = 1e3
#: Segments of the recording for the bootstrap, at least.
FIT_SEGMENTS = 6
#: The metric whose valley the local search follows (continuous and monotone in the
#: parameters that set the stick-slip frequency; :mod:`groanlab.validate.valley`).
GUIDE_METRIC = "stick_slip_frequency_error"
#: A value within this share of its range from a bound is "at the bound".
BOUND_SHARE = 0.01
#: Times the search starts again from a profile's point below the optimum (the
#: profiles, taken about the new optimum, follow each time).
PROFILE_RESTARTS = 1
#: A metric whose residual at the optimum exceeds this (in tolerances) is not
#: reproduced there (:func:`beyond_tolerance`).
REPRODUCED = 1.0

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
            raise GroanlabError(f"fit expects NAME=LOW:HIGH[:START], got {item!r}",
                                parameters=("fit",))
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise GroanlabError(f"fit {name}: bounds must be numbers, got {spec!r}",
                                parameters=("fit",)) from None
        if not all(math.isfinite(v) for v in values) or not values[0] < values[1]:
            raise GroanlabError(f"fit {name}: need finite LOW < HIGH, got {spec!r}",
                                parameters=("fit",))
        start = values[2] if len(values) == 3 else None
        out.append(FitParameter(name.strip(), values[0], values[1], start))
    if len({p.name for p in out}) != len(out):
        raise GroanlabError("fit: a parameter is named twice", parameters=("fit",))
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
                raise ParameterError(f"fit {p.name}: only for friction laws "
                                     f"{', '.join(laws)}, not {friction}", parameters=("fit",))
            target, ref = laws[friction]
            current = model_params[target] - model_params[ref]
        elif p.name in model_params:
            current = model_params[p.name]
        else:
            raise ParameterError(f"fit {p.name}: unknown parameter (known: "
                                 f"{', '.join([*model_params, *COMBINATIONS])})",
                                 parameters=("fit",))
        start = current if p.start is None else p.start
        if not p.lower <= start <= p.upper:
            raise ParameterError(f"fit {p.name}: start {start:g} lies outside "
                                 f"{p.lower:g}..{p.upper:g}", parameters=("fit",))
        starts[p.name] = start
    return starts


def chosen_metrics(spec: ValidationSpec) -> tuple[str, ...]:
    """The metrics the cost adds up: exactly the spec's enabled ones."""
    names = tuple(n for n, m in spec.metrics.items() if m.enabled)
    if not names:
        raise GroanlabError("fit: no metric is enabled (choose some with metrics)",
                            parameters=("metrics",))
    return names


def scored_metrics(names: Sequence[str], meas: Observation, how: Alongside,
                   spec: ValidationSpec) -> tuple[str, ...]:
    """The chosen metrics this recording can give, as the verdict scores them: those of
    a sensor it does not record (``rms_ratio_disc_accel`` without a disc channel) and
    those the window cannot resolve (:func:`~groanlab.validate.compare.not_applicable`,
    e.g. ``r200_difference`` on a window shorter than its pieces) are left out."""
    given = metric_values(meas, meas, band=how.conditioning.band_hz,
                          conditioning=how.conditioning)
    unresolved = not_applicable(meas, spec)
    kept = tuple(n for n in names if n in given and n not in unresolved)
    if not kept:
        raise GroanlabError("fit: none of the chosen metrics can be computed for this "
                            "recording's sensors", parameters=("metrics",))
    return kept


def metric_residuals(values: Mapping[str, tuple[float, float, float]],
                     names: Sequence[str], tolerances: np.ndarray) -> np.ndarray:
    """``d_i / tol_i`` of the metrics ``names`` (:func:`signed_deviation`);
    :data:`MISSING_RESIDUAL` for a metric that cannot be computed (the others are
    clipped at half of it, so a missing metric stays recognisable)."""
    out = np.empty(len(names))
    for i, name in enumerate(names):
        d = signed_deviation(name, *values.get(name, (math.nan,) * 3))
        tol = max(float(tolerances[i]), 1e-12)
        out[i] = (np.clip(d / tol, -MISSING_RESIDUAL / 2, MISSING_RESIDUAL / 2)
                  if math.isfinite(d) else MISSING_RESIDUAL)
    return out


@dataclass(frozen=True)
class _Problem:
    """Everything an evaluation needs; picklable, so it can run in worker processes."""

    spec: ValidationSpec
    how: Alongside
    base_params: dict[str, float]
    friction: str
    names: tuple[str, ...]
    metrics: tuple[str, ...]
    tolerances: np.ndarray
    band: tuple[float, float]
    measured: Observation
    segments: tuple[tuple[float, float, Observation], ...]

    @property
    def lowpass_hz(self) -> float:
        """Band limit (Hz) of the compared accelerations."""
        return self.how.conditioning.lowpass_hz


def _simulated(theta: np.ndarray, problem: _Problem):
    values = dict(zip(problem.names, theta, strict=True))
    params = physical_params(values, problem.base_params, problem.friction)
    _, sim_rec = run_alongside(problem.spec, problem.how, params=params)
    return sim_rec


def residuals(theta: np.ndarray, problem: _Problem) -> np.ndarray:
    """Whole-window residuals ``d_i / tol_i`` of the chosen metrics at ``theta``."""
    try:
        sim = analyse(_simulated(theta, problem), problem.spec, lowpass_hz=problem.lowpass_hz)
    except (ParameterError, GroanlabError):
        return np.full(len(problem.metrics), MISSING_RESIDUAL)
    values = metric_values(problem.measured, sim, band=problem.band,
                           conditioning=problem.how.conditioning)
    return metric_residuals(values, problem.metrics, problem.tolerances)


def segment_residuals(theta: np.ndarray, problem: _Problem) -> tuple[np.ndarray, np.ndarray]:
    """Whole-window residuals and those of every segment pair (metrics x segments)."""
    try:
        sim_rec = _simulated(theta, problem)
        sim = analyse(sim_rec, problem.spec, lowpass_hz=problem.lowpass_hz)
    except (ParameterError, GroanlabError):
        missing = np.full(len(problem.metrics), MISSING_RESIDUAL)
        return missing, np.repeat(missing[:, None], len(problem.segments), axis=1)
    cond = problem.how.conditioning
    whole = metric_residuals(metric_values(problem.measured, sim, band=problem.band,
                                           conditioning=cond),
                             problem.metrics, problem.tolerances)
    cols = []
    for a, b, meas in problem.segments:
        try:
            sim_part = analyse(sim_rec, problem.spec, t_from=a, t_to=b,
                               lowpass_hz=problem.lowpass_hz)
            part = metric_values(meas, sim_part, band=problem.band, conditioning=cond)
        except GroanlabError:
            part = {}
        cols.append(metric_residuals(part, problem.metrics, problem.tolerances))
    return whole, np.column_stack(cols) if cols else np.empty((whole.size, 0))


def _cost(r: np.ndarray) -> float:
    return float(np.sum(r * r))


def reproduces(residuals: np.ndarray) -> bool:
    """True when every residual ``d_i / tol_i`` is within :data:`REPRODUCED` (a metric
    the model cannot give, :data:`MISSING_RESIDUAL`, is not)."""
    return bool(np.all(np.abs(residuals) <= REPRODUCED))


def beyond_tolerance(metrics: Sequence[str], residuals: Sequence[float] | np.ndarray
                     ) -> dict[str, float]:
    """The metrics (name -> residual ``d_i / tol_i``) the model at the optimum does not
    reproduce within their tolerances (``|d_i / tol_i|`` above :data:`REPRODUCED`;
    those it cannot give at all, :data:`MISSING_RESIDUAL`, are left to the caller).

    Profiles and the Jacobian see the cost about the optimum only: a local optimum in
    another basin, or a model that misses the recording, is a bowl there too. Where a
    chosen metric lies beyond its tolerance at the best point, the model there does not
    reproduce the recording and no value is reported as fitted.
    """
    return {m: float(r) for m, r in zip(metrics, residuals, strict=True)
            if REPRODUCED < abs(r) < MISSING_RESIDUAL}


def _problem(spec: ValidationSpec, params: Sequence[FitParameter], recording: Path | str
             ) -> tuple[_Problem, dict[str, float], Any]:
    raw = measurement(spec, recording)
    how, meas_rec, meas = _measured_side(spec, raw)
    f_ss = meas.features.get("stick_slip_frequency_hz") or math.nan
    if not math.isfinite(f_ss):
        raise GroanlabError(f"{recording}: the recording shows no stick-slip to fit "
                            "(stick-slip features are missing)")
    factor = decimation_factor(how.fs, how.n, how.conditioning.lowpass_hz, f_ss)
    if factor > 1:
        how, meas_rec, meas = _measured_side(spec, decimated(raw, factor))
    model = build_model(spec.model, how.conditions)
    starts = _check_names(params, model.params, model.friction)
    lowpass_hz = how.conditioning.lowpass_hz
    segments = []
    for a, b in mx.segment_bounds(meas_rec.t_start, meas_rec.t_end,
                                  max(spec.segments, FIT_SEGMENTS)):
        try:
            segments.append((a, b, analyse(meas_rec, spec, t_from=a, t_to=b,
                                           lowpass_hz=lowpass_hz)))
        except GroanlabError:
            continue
    names = scored_metrics(chosen_metrics(spec), meas, how, spec)
    problem = _Problem(spec, how, dict(model.params), model.friction,
                       tuple(p.name for p in params), names,
                       np.array([spec.metrics[n].tolerance for n in names]),
                       psd_band(spec, how.conditioning), meas, tuple(segments))
    return problem, starts, model


def _measured_side(spec: ValidationSpec, raw: Recording
                   ) -> tuple[Alongside, Recording, Observation]:
    """The alongside settings, the conditioned measurement and its observation."""
    how = alongside(spec, raw)
    meas_rec = condition(raw, how.conditioning)
    return how, meas_rec, analyse(meas_rec, spec, lowpass_hz=how.conditioning.lowpass_hz)


def _flat_combination(evals: Evaluations, jac: np.ndarray, theta: np.ndarray,
                      lower: np.ndarray, upper: np.ndarray, slices: Sequence[Slice]
                      ) -> list[int]:
    """The indices of the parameters of the weakest direction when stepping ±SLICE_SPAN along it
    raises the cost by less than COMBINATION_RISE of what the single parameters' slices
    rise (a combination the metrics do not see)."""
    if theta.size < 2:
        return []
    v = weakest_direction(jac, theta)
    members = [j for j in range(theta.size) if abs(v[j]) > 0.3]
    base = evals(theta)
    rise = min(evals(np.clip(theta * (1.0 + sign * SLICE_SPAN * v), lower, upper)) - base
               for sign in (1.0, -1.0))
    if rise >= COMBINATION_RISE * min(end_rise(slices[j]) for j in members):
        return []
    return members


def _profiled(evals: Evaluations, problem: _Problem, theta: np.ndarray, box: Box,
              guide: int | None, parallel: Mapping[str, Any]
              ) -> tuple[np.ndarray, list[Slice], bool, int]:
    """The Jacobian from the grid neighbours of ``theta``, the slices (profiles along the
    guide's valley with two or more parameters and a guide) with their segments, whether
    they are profiles, and how many points were evaluated with their segments."""
    grids, points, index = slice_points(theta, box.lower, box.upper)
    evals.evaluate(points, **parallel)
    jac = neighbour_jacobian(evals, theta, grids)
    profiles = guide is not None and theta.size > 1
    if guide is not None and profiles:
        points = onto_profile(evals, box, points, index, guide,
                              jac[guide] / box.unit_scale(theta), **parallel)
    slices = run_slices(problem.names, grids, points, index,
                        functools.partial(segment_residuals, problem=problem), **parallel)
    return jac, slices, profiles, len(points)


def _warnings(params: Sequence[FittedParameter], rough: Sequence[str],
              ambiguous: Sequence[str], ends: Sequence[Mapping[str, Any]]
              ) -> tuple[str, ...]:
    out = []
    for name in rough:
        out.append(f"the cost is rough along {name} (several separated minima): "
                   "the optimum may be a local one")
    if ambiguous:
        costs = ", ".join(f"{e['cost']:.3g}" for e in ends)
        out.append(f"optimum not unique: local searches ended apart in "
                   f"{', '.join(ambiguous)} at similar costs ({costs})")
    for p in params:
        if p.at_bound:
            out.append(f"{p.name} = {p.value:.6g} is at a bound ({p.lower:g}..{p.upper:g}): "
                       "widen the bounds")
        if not p.identifiable:
            out.append(f"{p.name} is not identifiable from these metrics: reported, not "
                       "fitted")
    return tuple(out)


def fit(spec: ValidationSpec, params: Sequence[FitParameter], *,
        recording: str | Path | None = None, global_points: int | None = None,
        scheduler: Any = None, workers: int | None = None,
        progress: str | None = "fit") -> FitResult:
    """Fit ``params`` of the spec's model to the recording's chosen metrics.

    Parameters
    ----------
    spec : ValidationSpec
        Model, conditions, analysis settings and metrics (the enabled ones make the
        cost; its ``[model.params]`` give the start).
    params : sequence of FitParameter
        Names (model parameters or :data:`COMBINATIONS`) and bounds.
    recording : path, optional
        The recording (default: the spec's single recording).
    global_points : int, optional
        Size of the global sample (default ``8 × len(params)``; 0: the start only).
    scheduler, workers, progress
        Where the global stage and the slices run (:func:`groanlab._util.parallel.parallel_map`).

    Returns
    -------
    FitResult
    """
    if not params:
        raise GroanlabError("nothing to fit: give fit NAME=LOW:HIGH", parameters=("fit",))
    unconditioned = build_model(spec.model, {})  # bad names fail before any reading
    _check_names(params, unconditioned.params, unconditioned.friction)
    if recording is None:
        paths = spec.recording_paths()
        if len(paths) != 1:
            raise GroanlabError(f"fit needs one recording, the spec names {len(paths)}")
        recording = paths[0]
    problem, starts, model = _problem(spec, params, recording)
    lower = np.array([p.lower for p in params])
    upper = np.array([p.upper for p in params])
    start = np.array([starts[p.name] for p in params])
    evals = Evaluations(functools.partial(residuals, problem=problem))
    n_global = 8 * len(params) if global_points is None else int(global_points)
    guide = (problem.metrics.index(GUIDE_METRIC) if GUIDE_METRIC in problem.metrics
             else None)
    parallel = {"scheduler": scheduler, "workers": workers, "progress": progress}
    theta, cost, ends = multi_start(evals, lower, upper, start, n_global, guide=guide,
                                    reproduced=reproduces, **parallel)
    box = Box(lower, upper)
    segment_points = 0
    for restart in range(PROFILE_RESTARTS + 1):
        jac, slices, profiles, n = _profiled(evals, problem, theta, box, guide, parallel)
        segment_points += n
        lowest, lowest_cost = lowest_point(evals)
        if restart == PROFILE_RESTARTS or not lowest_cost < cost - MIN_GAIN:
            break
        polish(evals, box, [lowest], ends, guide=guide, reproduced=reproduces, **parallel)
        best = min(ends, key=lambda e: e["cost"])
        theta, cost = np.array(best["end"]), float(best["cost"])
    ident = identifiability(jac, theta, problem.names)
    weak = [] if profiles else _flat_combination(evals, jac, theta, lower, upper, slices)
    span = upper - lower
    ambiguous = not_unique(ends, theta, cost, span)
    ident["non_identifiable"] = sorted({*ident["non_identifiable"],
                                        *(problem.names[j] for j in (*weak, *ambiguous))})
    final = evals.at(theta)
    missing = [m for m, r in zip(problem.metrics, final, strict=True)
               if r == MISSING_RESIDUAL]
    beyond = beyond_tolerance(problem.metrics, final)
    fitted = []
    found = uncertainties(slices, [not missing and not beyond
                                   and p.name not in ident["non_identifiable"]
                                   for p in params], None if profiles else jac)
    for j, p in enumerate(params):
        sigma, identifiable = found[j]
        fitted.append(FittedParameter(
            p.name, float(theta[j]), sigma, float(start[j]), p.lower, p.upper, identifiable,
            bool(min(theta[j] - p.lower, p.upper - theta[j]) <= BOUND_SHARE * span[j]),
            slices[j]))
    values = dict(zip(problem.names, theta.tolist(), strict=True))
    model_params = physical_params(values, problem.base_params, problem.friction)
    warnings_ = _warnings(fitted, [s.name for s in slices if is_rough(s)],
                          [problem.names[j] for j in ambiguous], ends)
    if beyond:
        off = ", ".join(f"{m} {r:+.2g}" for m, r in beyond.items())
        warnings_ = (f"at the optimum the model does not reproduce the recording ({off} "
                     "tolerances): a local optimum, or a model that misses it; nothing "
                     "is fitted", *warnings_)
    if missing:
        warnings_ = (f"at the optimum the model does not produce {', '.join(missing)} "
                     "(no stick-slip, or the simulation failed): nothing is fitted",
                     *warnings_)
    return FitResult(
        params={p.name: p for p in fitted}, model_params=model_params, cost=_cost(final),
        cost_at_start=evals(start), metrics=problem.metrics,
        residuals=tuple(float(r) for r in final),
        evaluations=len(evals.cost) + segment_points, profiles=profiles,
        starts=tuple(ends), warnings=warnings_,
        identifiability={k: v for k, v in ident.items() if k != "uncertainty"},
        recording=str(recording), model={"name": model.name, "friction": model.friction},
        spec=spec.with_params(model_params))

def _relative(path: str | Path, folder: Path) -> str:
    return os.path.relpath(Path(path).resolve(), folder.resolve())


def write_fitted_spec(spec: ValidationSpec, path: str | Path) -> Path:
    """Write ``spec`` (e.g. ``fit(...)["spec"]``) as a TOML spec file, atomically.

    Paths are rewritten relative to the new file's folder, so the written spec validates
    wherever it is put. Outputs that would lie outside that folder are left out (with a
    warning): a spec's outputs must stay inside its folder.
    """
    path = Path(path)
    if path.suffix.lower() != ".toml":
        raise GroanlabError(f"-o {path}: a spec's name must end in .toml")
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
    outputs = {}
    for key, value in (("rrd", spec.rrd), ("report", spec.report), ("results", spec.results)):
        if value is None:
            continue
        if not Path(value).resolve().is_relative_to(folder.resolve()):
            warnings.warn(f"{path}: [outputs] {key} = {value} is outside the spec's folder "
                          "and is left out", GroanlabWarning, stacklevel=2)
            continue
        outputs[key] = _relative(value, folder)
    raw.pop("outputs", None)
    if outputs:
        raw["outputs"] = outputs
    with atomic_open(path, "wb") as fh:
        fh.write(b"# groanlab fitted spec\n")
        tomli_w.dump(raw, fh)
    return path
