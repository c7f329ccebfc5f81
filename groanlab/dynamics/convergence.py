"""Convergence checks: does a period or chaos verdict survive a more careful re-run?

Each verdict is re-computed with

- a longer transient (``TRANSIENT_FACTOR`` times: an unsettled transient looks aperiodic),
- tighter integrator tolerances (``TOLERANCE_FACTOR`` smaller; Lyapunov: a smaller RK4
  step), and
- less smoothing of the friction law (``tanh-exp``: ``sigma`` times ``SMOOTHING_FACTOR``;
  ``linear``: ``v_eps`` divided by it; switch laws have no smoothing to reduce),

and the output says whether the verdict held (``converged``) beside every variant's
verdict.

Chaos verdict of a spectrum: ``"chaotic"`` when the maximal exponent is above its own
uncertainty (3 times its drift over the second half of the run, and at least
``CHAOS_FLOOR`` times the spectrum's magnitude), else ``"regular"``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from groanlab.dynamics.lyapunov import LyapunovSpectrum
from groanlab.dynamics.model_lyapunov import model_lyapunov, stable_step
from groanlab.dynamics.runs import RunSettings, period_verdict
from groanlab.models.lumped import Model

TRANSIENT_FACTOR = 4.0
TOLERANCE_FACTOR = 100.0
SMOOTHING_FACTOR = 2.0
CHAOS_FLOOR = 1e-4


def less_smoothing(model: Model) -> tuple[Model, str] | None:
    """``model`` with its friction law less smoothed, and a label; None if not smoothed."""
    law = model.friction
    if law == "tanh-exp" and "sigma" in model.params:
        sigma = model.params["sigma"] * SMOOTHING_FACTOR
        return model.with_params(sigma=sigma), f"sigma = {sigma:g}"
    if law == "linear" and "v_eps" in model.params:
        v_eps = model.params["v_eps"] / SMOOTHING_FACTOR
        return model.with_params(v_eps=v_eps), f"v_eps = {v_eps:g}"
    return None


def period_variants(model: Model, settings: RunSettings) -> list[tuple[str, Model, RunSettings]]:
    """The re-runs of a period verdict: (label, model, settings)."""
    out = [("longer transient", model,
            dataclasses.replace(settings, transient=settings.transient * TRANSIENT_FACTOR)),
           ("tighter tolerance", model,
            dataclasses.replace(settings, rtol=settings.rtol / TOLERANCE_FACTOR,
                                atol=settings.atol / TOLERANCE_FACTOR))]
    smoother = less_smoothing(model)
    if smoother is not None:
        out.append((f"less smoothing ({smoother[1]})", smoother[0], settings))
    return out


def check_period(model: Model, settings: RunSettings, *, x0=None,
                 base: dict | None = None) -> dict[str, Any]:
    """Re-run a period verdict with the variants; ``converged`` if every period agrees.

    Returns
    -------
    dict
        ``{"converged": bool, "period": base period, "variants": [{"name", "period",
        "aperiodic"}, ...]}``.
    """
    base = base if base is not None else period_verdict(model, settings, x0)
    variants = []
    for label, variant_model, variant_settings in period_variants(model, settings):
        verdict = period_verdict(variant_model, variant_settings, x0)
        variants.append({"name": label, "period": verdict["period"],
                         "aperiodic": verdict["aperiodic"]})
    return {"converged": all(v["period"] == base["period"] for v in variants),
            "period": base["period"], "variants": variants}


def chaos_verdict(spectrum: LyapunovSpectrum) -> dict[str, Any]:
    """``"chaotic"`` or ``"regular"`` from the maximal exponent and its drift (1/s)."""
    history = spectrum.history
    if len(history) >= 4:
        half = history[len(history) // 2:, 1]
        drift = float(np.max(half) - np.min(half))
    else:
        drift = float("inf")
    finite = spectrum.exponents[np.isfinite(spectrum.exponents)]
    scale = float(np.max(np.abs(finite))) if finite.size else 0.0
    threshold = max(3.0 * drift, CHAOS_FLOOR * scale)
    maximal = spectrum.maximal
    return {"verdict": "chaotic" if maximal > threshold else "regular",
            "maximal_exponent": maximal, "uncertainty": threshold}


def check_chaos(model: Model, *, duration: float, transient: float, dt: float | None = None,
                x0=None, n_exponents: int | None = None,
                base: LyapunovSpectrum | None = None) -> dict[str, Any]:
    """Re-run a Lyapunov verdict: longer transient, half the RK4 step, less smoothing.

    Returns
    -------
    dict
        ``{"converged": bool, "verdict": ..., "variants": [{"name", "verdict",
        "maximal_exponent", "uncertainty"}, ...]}``.
    """
    step = dt if dt is not None else stable_step(model)
    options = dict(duration=duration, x0=x0, n_exponents=n_exponents)
    base = base or model_lyapunov(model, transient=transient, dt=step, **options)
    reference = chaos_verdict(base)
    runs = [("longer transient", model, transient * TRANSIENT_FACTOR, step),
            ("smaller step", model, transient, step / 2)]
    smoother = less_smoothing(model)
    if smoother is not None:
        runs.append((f"less smoothing ({smoother[1]})", smoother[0], transient, None))
    variants = []
    for label, variant_model, variant_transient, variant_dt in runs:
        spectrum = model_lyapunov(variant_model, transient=variant_transient, dt=variant_dt,
                                  **options)
        variants.append({"name": label, **chaos_verdict(spectrum)})
    return {"converged": all(v["verdict"] == reference["verdict"] for v in variants),
            **reference, "variants": variants}
