"""What a report states besides its figures: header, criteria, conditions, parameters,
settings — as rows of plain strings, for the HTML report and the Rerun text documents.

Every value carries its unit. The criterion of each metric is explained in one sentence
(:data:`WHY`: why an NVH engineer compares it); :data:`RULE` states the decision rule of
:func:`groanlab.validate.metrics.status` (tolerance and coverage of the uncertainty).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from groanlab.recording import Recording
from groanlab.validate.metrics import COVERAGE, METRICS
from groanlab.viz.content import format_value, metric_status

#: Why each metric is compared (one sentence each; the definition is the metric's own
#: ``description``).
WHY: dict[str, str] = {
    "stick_slip_frequency_error": "The breakaway rate is the fundamental of creep groan: a "
    "model that sticks and slips at another rate makes another noise.",
    "groan_frequency_error": "The pad-acceleration peak in the groan band is the pitch a "
    "listener hears and the line an NVH engineer tracks.",
    "stick_fraction_difference": "The share of time in stick says how strongly the pad "
    "locks to the disc, which sets the shape of the force sawtooth.",
    "mean_stick_error": "The stick duration is set by the drive stiffness and the static "
    "friction: it checks the stick part of the cycle on its own.",
    "mean_slip_error": "The slip duration is set by the pad-caliper natural frequency and "
    "damping: it checks the slip part of the cycle on its own.",
    "rms_ratio_pad_accel": "The vibration level of the pad decides whether the groan is "
    "audible; a right frequency at the wrong level is not a valid model.",
    "rms_ratio_disc_accel": "The disc level checks that the energy is shared between pad "
    "and disc as measured, not only its total.",
    "psd_log_spectral_distance": "Third-octave levels are how noise is rated; their RMS dB "
    "difference compares the whole spectral shape, harmonics included.",
    "r200_difference": "The share of displacement power below 200 Hz separates creep groan "
    "(low, tonal) from higher-frequency noises (Seemann-Hetzler).",
    "spectral_centroid_error": "The spectral centre of gravity shifts when the harmonic "
    "content changes even if the fundamental is right.",
    "limit_cycle_distance": "The averaged relative-velocity cycle compares the stick-slip "
    "waveform itself, independent of level and frequency.",
    "nrmse_aligned": "The aligned time-trace error is the strictest check: the model must "
    "reproduce the measured waveform sample by sample over a few cycles.",
}

#: Units of the operating conditions (SI).
CONDITION_UNITS = {"normal_force": "N", "sliding_speed": "m/s", "brake_pressure": "Pa",
                   "wheel_speed": "rad/s"}


@dataclass(frozen=True)
class Row:
    """One table row: a name, a value with its unit, and a note (source or meaning)."""

    name: str
    value: str
    unit: str = ""
    note: str = ""

    def to_dict(self) -> dict[str, str]:
        """``{"name", "value", "unit", "note"}``."""
        return dict(self.__dict__)


#: The decision rule of every metric (:func:`groanlab.validate.metrics.status`).
RULE = (f"A metric passes when its deviation d (|value|, or |value − 1| for a ratio) plus "
        f"{COVERAGE:g} u stays within the tolerance, fails when d − {COVERAGE:g} u exceeds "
        f"it, and is undecided in between; u is the 1σ uncertainty, the standard error of "
        f"the metric over segments of the recording.")


def tolerance_text(name: str, metric: Mapping[str, Any]) -> str:
    """``"|v| ≤ 0.05"`` or ``"|v − 1| ≤ 0.3"``: the tolerance as the rule applies it."""
    rule = metric.get("rule") or (METRICS[name].rule if name in METRICS else "abs")
    dev = "|v − 1|" if rule == "ratio" else "|v|"
    return f"{dev} ≤ {format_value(metric.get('tolerance'))}"


def criteria(validation: Mapping[str, Any]) -> list[dict[str, str]]:
    """Metric table rows: name, value, tolerance (as the rule applies it), uncertainty,
    unit, status, measured and model values, what it is and why it is compared."""
    rows = []
    for name, m in (validation.get("metrics") or {}).items():
        rows.append({"name": name, "value": format_value(m.get("value")),
                     "tolerance": tolerance_text(name, m),
                     "uncertainty": format_value(m.get("uncertainty")),
                     "unit": m.get("unit") or "-", "status": metric_status(m),
                     "measured": format_value(m.get("measured")),
                     "model": format_value(m.get("model")),
                     "description": m.get("description") or "",
                     "why": WHY.get(name, "")})
    return rows


def conditions(measured: Recording | None, validation: Mapping[str, Any] | None
               ) -> list[Row]:
    """Operating conditions with units and where each came from: the model's (with the
    validation's sources), else the recording's metadata."""
    model = (validation or {}).get("model") or {}
    rows = []
    sources = model.get("condition_sources") or {}
    for name, value in (model.get("conditions") or {}).items():
        rows.append(Row(name, format_value(value), CONDITION_UNITS.get(name, ""),
                        sources.get(name, "the model's parameters (not in the recording)")))
    given = {r.name for r in rows}
    for name, value in ((measured.meta.get("conditions") or {}) if measured else {}).items():
        if name not in given:
            rows.append(Row(name, format_value(value), CONDITION_UNITS.get(name, ""),
                            "recording metadata"))
    return rows


def _parameter_units(model_name: str | None) -> dict[str, tuple[str, str]]:
    """Parameter name -> (unit, meaning) of a preset and its friction laws ({} if unknown)."""
    from groanlab.errors import GroanlabError
    from groanlab.models.presets import describe

    try:
        entry = describe(str(model_name))
    except (GroanlabError, KeyError):
        return {}
    found = {p["name"]: (p["unit"], p["doc"]) for p in entry["params"]}
    for params in entry["friction_params"].values():
        found.update({p["name"]: (p["unit"], p["doc"]) for p in params})
    return found


def model_of(validation: Mapping[str, Any] | None, simulated: Recording | None
             ) -> dict[str, Any]:
    """The model entry of the validation, else the one the simulated recording carries
    (``name``, ``friction``, ``params``), else ``{}``."""
    model = dict((validation or {}).get("model") or {})
    if not model and simulated is not None and simulated.meta.get("model"):
        meta = simulated.meta
        model = {"name": meta["model"], "friction": meta.get("friction"),
                 "params": dict(meta.get("params") or {})}
    return model


def parameters(model: Mapping[str, Any]) -> tuple[list[Row], list[Row]]:
    """``(structure parameters, friction coefficients)`` of the model, with units."""
    from groanlab.models.friction import LAWS

    law = LAWS.get(str(model.get("friction")))
    law_names = {p.name for p in law.params} if law is not None else set()
    units = _parameter_units(model.get("name"))
    structure, friction = [], []
    for name, value in (model.get("params") or {}).items():
        unit, doc = units.get(name, ("", ""))
        (friction if name in law_names else structure).append(
            Row(name, format_value(value), unit, doc))
    return structure, friction


def settings(analysis: Any, validation: Mapping[str, Any] | None) -> list[Row]:
    """Analysis and validation settings that change the numbers: band, filters, windows."""
    rows = []
    if analysis is not None:
        s = analysis.settings
        band = s.get("groan_band_hz")
        if band:
            rows.append(Row("groan band", f"{band[0]:g}-{band[1]:g}", "Hz",
                            "groan frequency and level are taken in it"))
        rows += [Row("high-pass", format_value(s.get("highpass_hz")), "Hz",
                     "zero-phase, after each integration; stick detection median window"),
                 Row("spectral resolution", format_value(s.get("spectral_resolution_hz")),
                     "Hz", "Welch PSD bin width"),
                 Row("stick detection", str(s.get("stick_method") or "-"), "", ""),
                 Row("analysis window", f"{format_value(s.get('t_from'))} to "
                     f"{format_value(s.get('t_to'))}", "s", "- : whole record")]
    cfg = (validation or {}).get("settings") or {}
    cond = cfg.get("conditioning") or {}
    if cond.get("band_hz"):
        rows.append(Row("metric band", f"{cond['band_hz'][0]:g}-{cond['band_hz'][1]:g}", "Hz",
                        "third-octave bands of the PSD metric"))
    if cond.get("lowpass_hz") is not None:
        rows.append(Row("low-pass", format_value(cond["lowpass_hz"]), "Hz",
                        "applied to measured and simulated alike"))
    if cond.get("hum_hz"):
        rows.append(Row("hum lines removed", ", ".join(format_value(h) for h in cond["hum_hz"]),
                        "Hz", "left out of the spectral metrics"))
    if cfg.get("segments") is not None:
        rows.append(Row("segments", str(cfg["segments"]), "",
                        "equal segment pairs for the uncertainties"))
    transient = ((validation or {}).get("model") or {}).get("transient_s")
    if transient is not None:
        rows.append(Row("model transient", format_value(transient), "s",
                        "simulated start-up dropped"))
    return rows


def header(measured: Recording | None, simulated: Recording | None,
           validation: Mapping[str, Any] | None, analysis: Any) -> list[Row]:
    """Recording, model, test conditions, date and software in a few rows."""
    from groanlab import __version__
    from groanlab.viz.markdown import iso_start

    main = measured if measured is not None else simulated
    model = (validation or {}).get("model") or {}
    name = model.get("name") or (simulated.meta.get("model") if simulated else None)
    conds = ", ".join(f"{r.name.replace('_', ' ')} {r.value} {r.unit}".strip()
                      for r in conditions(measured, validation)) or "not recorded"
    rows = [Row("recording", str(main.meta.get("source") or "-"), "",
                f"{main.meta.get('format') or '-'}, {format_value(main.duration)} s, "
                f"{len(main)} channels"),
            Row("model", str(name or "-"), "", f"friction {model.get('friction') or '-'}"),
            Row("test conditions", conds),
            Row("recorded (UTC)", iso_start(main.start_ns) or "unknown"),
            Row("software", f"groanlab {__version__}")]
    if analysis is not None:
        f0 = analysis.features.get("groan_frequency_hz")
        rows.insert(3, Row("groan frequency (measured)", format_value(f0), "Hz",
                           "pad-acceleration PSD peak in the groan band"))
    return rows
