"""Convergence checks: does a period or chaos verdict survive a more careful re-run?

Each verdict is re-computed with

- a longer transient (``TRANSIENT_FACTOR`` times: an unsettled transient looks aperiodic),
- tighter integrator tolerances (``TOLERANCE_FACTOR`` smaller), and
- less smoothing of the friction law (``tanh-exp``: ``sigma`` times ``SMOOTHING_FACTOR``;
  ``linear``: ``v_eps`` divided by it; switch laws have no smoothing to reduce),

and the output says whether the verdict held (``converged``) beside every variant's
verdict.

Chaos verdict of a spectrum (:func:`chaos_verdict`): ``"chaotic"``, ``"regular"`` or
``"undecided"`` from the maximal exponent's 2-sigma interval.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from groanlab.dynamics.lyapunov import RTOL, LyapunovSpectrum
from groanlab.dynamics.model_lyapunov import model_lyapunov
from groanlab.dynamics.runs import RunSettings, period_verdict
from groanlab.models.lumped import Model

TRANSIENT_FACTOR = 4.0
TOLERANCE_FACTOR = 100.0
SMOOTHING_FACTOR = 2.0
#: Exponents within ZERO_BAND times the spectrum's largest magnitude count as zero.
ZERO_BAND = 1e-3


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


def longer_transient(settings: RunSettings, base_transient: float) -> RunSettings:
    """``settings`` with TRANSIENT_FACTOR times the transient the base run integrated."""
    longer = TRANSIENT_FACTOR * float(base_transient)
    if settings.transient is not None:
        return dataclasses.replace(settings, transient=longer)
    return dataclasses.replace(settings, min_transient=longer,
                               max_transient=max(settings.max_transient,
                                                 longer + 2 * settings.duration))


def period_variants(model: Model, settings: RunSettings,
                    base_transient: float) -> list[tuple[str, Model, RunSettings]]:
    """The re-runs of a period verdict: (label, model, settings)."""
    out = [("longer transient", model, longer_transient(settings, base_transient)),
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
        ``{"converged": bool, "period": base period, "variants": [{"name", "status",
        "period", "aperiodic", "transient"}, ...]}``.
    """
    base = base if base is not None else period_verdict(model, settings, x0)
    variants = []
    for label, variant_model, variant_settings in period_variants(model, settings,
                                                                  base["transient"]):
        verdict = period_verdict(variant_model, variant_settings, x0)
        variants.append({"name": label, "status": verdict["status"],
                         "period": verdict["period"], "aperiodic": verdict["aperiodic"],
                         "transient": verdict["transient"]})
    held = all(v["period"] == base["period"] and v["status"] == base["status"]
               for v in variants)
    return {"converged": held and base["status"] != "still settling",
            "period": base["period"], "status": base["status"], "variants": variants}


def chaos_verdict(spectrum: LyapunovSpectrum) -> dict[str, Any]:
    """``"chaotic"``, ``"regular"`` or ``"undecided"`` from the maximal exponent (1/s).

    With ``lambda_1`` and its standard error ``sigma``, and the zero band ``eps =
    ZERO_BAND * max |lambda_i|`` (the flow direction of a periodic orbit has exponent 0
    to within the integration error): chaotic if ``lambda_1 - 2 sigma > eps``, regular if
    ``lambda_1 + 2 sigma <= eps``, else undecided (the 2-sigma interval straddles zero).
    ``uncertainty`` is ``2 sigma``.
    """
    finite = spectrum.exponents[np.isfinite(spectrum.exponents)]
    scale = float(np.max(np.abs(finite))) if finite.size else 0.0
    band = ZERO_BAND * scale
    maximal = spectrum.maximal
    sigma = float(spectrum.uncertainties[0]) if len(spectrum.uncertainties) else np.inf
    if maximal - 2 * sigma > band:
        verdict = "chaotic"
    elif maximal + 2 * sigma <= band:
        verdict = "regular"
    else:
        verdict = "undecided"
    return {"verdict": verdict, "maximal_exponent": maximal, "uncertainty": 2 * sigma,
            "zero_band": band}


def check_chaos(model: Model, *, duration: float | None, transient: float | None,
                x0=None, n_exponents: int | None = None,
                base: LyapunovSpectrum | None = None) -> dict[str, Any]:
    """Re-run a Lyapunov verdict: longer transient, tighter tolerance, less smoothing.

    Returns
    -------
    dict
        ``{"converged": bool, "verdict": ..., "variants": [{"name", "verdict",
        "maximal_exponent", "uncertainty"}, ...]}``.
    """
    options = dict(duration=duration, x0=x0, n_exponents=n_exponents)
    base = base or model_lyapunov(model, transient=transient, **options)
    reference = chaos_verdict(base)
    longer = TRANSIENT_FACTOR * max(base.transient, 1.0)
    runs: list[tuple[str, Any, dict[str, Any]]] = [
            ("longer transient", model, dict(transient=longer)),
            ("tighter tolerance", model, dict(transient=transient,
                                               rtol=RTOL / TOLERANCE_FACTOR))]
    smoother = less_smoothing(model)
    if smoother is not None:
        runs.append((f"less smoothing ({smoother[1]})", smoother[0],
                     dict(transient=transient)))
    variants = []
    for label, variant_model, extra in runs:
        spectrum = model_lyapunov(variant_model, **options, **extra)
        variants.append({"name": label, **chaos_verdict(spectrum)})
    return {"converged": all(v["verdict"] == reference["verdict"] for v in variants),
            **reference, "variants": variants}
