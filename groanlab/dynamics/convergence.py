"""Convergence checks: does a period or chaos verdict survive a more careful re-run?

Each verdict is re-computed with

- a longer transient (``TRANSIENT_FACTOR`` times: an unsettled transient looks aperiodic),
- tighter integrator tolerances (``TOLERANCE_FACTOR`` smaller), and
- less smoothing of the friction law (``tanh-exp``: ``sigma`` times ``SMOOTHING_FACTOR``;
  ``linear``: ``v_eps`` divided by it; switch laws have no smoothing to reduce),

and the result (:class:`PeriodCheck`, :class:`ChaosCheck`) says whether the verdict held
(``converged``) beside every variant's verdict.

Chaos verdict of a spectrum (:func:`chaos_verdict`, a :class:`ChaosVerdict`):
``"chaotic"``, ``"regular"`` or ``"undecided"`` from the maximal exponent's 2-sigma
interval.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from groanlab.dynamics.lyapunov import LAMBDA_FLOOR, RTOL, LyapunovSpectrum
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
        return replace(settings, transient=longer)
    return replace(settings, min_transient=longer,
                               max_transient=max(settings.max_transient,
                                                 longer + 2 * settings.duration))


def period_variants(model: Model, settings: RunSettings,
                    base_transient: float) -> list[tuple[str, Model, RunSettings]]:
    """The re-runs of a period verdict: (label, model, settings)."""
    out = [("longer transient", model, longer_transient(settings, base_transient)),
           ("tighter tolerance", model,
            replace(settings, rtol=settings.rtol / TOLERANCE_FACTOR,
                                atol=settings.atol / TOLERANCE_FACTOR))]
    smoother = less_smoothing(model)
    if smoother is not None:
        out.append((f"less smoothing ({smoother[1]})", smoother[0], settings))
    return out


@dataclass(frozen=True)
class PeriodVariant:
    """One re-run of a period verdict.

    Attributes
    ----------
    name : str
        What changed (``"longer transient"``, ``"tighter tolerance"``,
        ``"less smoothing (sigma = ...)"``).
    status : str
        ``"periodic"``, ``"equilibrium"``, ``"aperiodic"`` or ``"still settling"``.
    period : int or None
        Section points per orbit (None when aperiodic or settling).
    aperiodic : bool
    transient : float
        Time integrated before the kept window (s).
    """

    name: str
    status: str
    period: int | None
    aperiodic: bool
    transient: float

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name."""
        return asdict(self)


@dataclass(frozen=True)
class PeriodCheck:
    """A period verdict and its re-runs (:func:`check_period`).

    Attributes
    ----------
    converged : bool
        Every variant found the base period and status, and the base run settled.
    period : int or None
        The base run's period.
    status : str
        The base run's status.
    variants : tuple of PeriodVariant
    """

    converged: bool
    period: int | None
    status: str
    variants: tuple[PeriodVariant, ...]

    def to_dict(self) -> dict[str, Any]:
        """``{"converged", "period", "status", "variants": [{"name", "status", "period",
        "aperiodic", "transient"}, ...]}``."""
        return {"converged": self.converged, "period": self.period, "status": self.status,
                "variants": [v.to_dict() for v in self.variants]}


def check_period(model: Model, settings: RunSettings, *, x0=None,
                 base: Mapping[str, Any] | None = None) -> PeriodCheck:
    """Re-run a period verdict with the variants; ``converged`` if every period agrees.

    Parameters
    ----------
    model : Model
    settings : RunSettings
        How the base verdict was (or is) computed.
    x0 : array (2n,), optional
        Initial state.
    base : mapping, optional
        The base run's verdict (:func:`groanlab.dynamics.runs.period_verdict`), when
        already computed.

    Returns
    -------
    PeriodCheck
    """
    base = base if base is not None else period_verdict(model, settings, x0)
    variants = []
    for label, variant_model, variant_settings in period_variants(model, settings,
                                                                  base["transient"]):
        verdict = period_verdict(variant_model, variant_settings, x0)
        variants.append(PeriodVariant(label, verdict["status"], verdict["period"],
                                      bool(verdict["aperiodic"]),
                                      float(verdict["transient"])))
    held = all(v.period == base["period"] and v.status == base["status"] for v in variants)
    return PeriodCheck(held and base["status"] != "still settling", base["period"],
                       base["status"], tuple(variants))


@dataclass(frozen=True)
class ChaosVerdict:
    """The chaos verdict of one Lyapunov spectrum (:func:`chaos_verdict`).

    Attributes
    ----------
    verdict : str
        ``"chaotic"``, ``"regular"`` or ``"undecided"``.
    maximal_exponent : float
        ``lambda_1`` (1/s).
    uncertainty : float
        Two standard errors of ``lambda_1`` (1/s).
    zero_band : float
        Exponents within it count as zero (1/s).
    """

    verdict: str
    maximal_exponent: float
    uncertainty: float
    zero_band: float

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name."""
        return asdict(self)


def chaos_verdict(spectrum: LyapunovSpectrum) -> ChaosVerdict:
    """``"chaotic"``, ``"regular"`` or ``"undecided"`` from the maximal exponent (1/s).

    With ``lambda_1`` and its standard error ``sigma``, and the zero band ``eps =
    ZERO_BAND * max(max |lambda_i|, LAMBDA_FLOOR)`` over the finite exponents (the flow
    direction of a periodic orbit has exponent 0 to within the integration error; the
    floor keeps the band from vanishing where every other exponent collapsed to -inf,
    as on a Coulomb stick-slip cycle): chaotic if ``lambda_1 - 2 sigma > eps``, regular
    if ``lambda_1 + 2 sigma <= eps``, else undecided (the 2-sigma interval straddles
    zero). ``uncertainty`` is ``2 sigma``.
    """
    finite = spectrum.exponents[np.isfinite(spectrum.exponents)]
    scale = float(np.max(np.abs(finite))) if finite.size else 0.0
    band = ZERO_BAND * max(scale, LAMBDA_FLOOR)
    maximal = spectrum.maximal
    sigma = float(spectrum.uncertainties[0]) if len(spectrum.uncertainties) else np.inf
    if maximal - 2 * sigma > band:
        verdict = "chaotic"
    elif maximal + 2 * sigma <= band:
        verdict = "regular"
    else:
        verdict = "undecided"
    return ChaosVerdict(verdict, float(maximal), 2 * sigma, band)


@dataclass(frozen=True)
class ChaosVariant:
    """One re-run of a chaos verdict: what changed (``name``) and its verdict."""

    name: str
    chaos: ChaosVerdict

    def to_dict(self) -> dict[str, Any]:
        """``{"name", "verdict", "maximal_exponent", "uncertainty", "zero_band"}``."""
        return {"name": self.name, **self.chaos.to_dict()}


@dataclass(frozen=True)
class ChaosCheck:
    """A chaos verdict and its re-runs (:func:`check_chaos`).

    Attributes
    ----------
    converged : bool
        Every variant reached the base verdict.
    base : ChaosVerdict
        The verdict of the base spectrum.
    variants : tuple of ChaosVariant
    """

    converged: bool
    base: ChaosVerdict
    variants: tuple[ChaosVariant, ...]

    def to_dict(self) -> dict[str, Any]:
        """``{"converged", "verdict", "maximal_exponent", "uncertainty", "zero_band",
        "variants": [...]}``."""
        return {"converged": self.converged, **self.base.to_dict(),
                "variants": [v.to_dict() for v in self.variants]}


def check_chaos(model: Model, *, duration: float | None, transient: float | None,
                x0=None, n_exponents: int | None = None,
                base: LyapunovSpectrum | None = None) -> ChaosCheck:
    """Re-run a Lyapunov verdict: longer transient, tighter tolerance, less smoothing.

    Parameters
    ----------
    model : Model
        A model with a smooth friction law.
    duration, transient : float or None
        As for :func:`groanlab.dynamics.model_lyapunov.model_lyapunov` (s).
    x0 : array (2n,), optional
        Initial state.
    n_exponents : int, optional
        Exponents computed (default all).
    base : LyapunovSpectrum, optional
        The base spectrum, when already computed.

    Returns
    -------
    ChaosCheck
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
    variants = tuple(ChaosVariant(label, chaos_verdict(model_lyapunov(variant_model,
                                                                      **options, **extra)))
                     for label, variant_model, extra in runs)
    return ChaosCheck(all(v.chaos.verdict == reference.verdict for v in variants),
                      reference, variants)
