"""The validation spec: which recording, which model, which metrics, which outputs.

A spec is a TOML file (schema below, examples in ``docs/validation-spec.md``). Paths in
it are relative to the spec file. Unknown keys and values of the wrong type are errors
that name the line. The command-line short form
(``groanlab validate RECORDING --model PRESET ...``) builds the same spec through
:func:`spec_from_dict`, so both forms are checked by one code path.

=========================  ========  =====================================================
key                        type      meaning (default)
=========================  ========  =====================================================
``recording``              str/list  recording path(s) or glob(s), relative to the spec
``format``                 str       reader format name (guessed from suffix/content)
``fs``                     float     sample rate of the recording, Hz (the file's)
``time_column``            str       column/variable holding the time (found by name)
``[channels.ROLE]``        str/table ``source``, ``sensitivity``, ``sensitivity_unit``,
                                     ``factor``, ``unit``, ``sign``, ``axis`` (see
                                     :class:`groanlab.io.channels.Channel`); roles guessed
                                     when the table is absent
``[analysis] from, to``    float     analysis window, s from the recording start (all)
``[analysis] highpass_hz`` float     high-pass cutoff, Hz (the analysis default)
``[analysis] segments``    int       segments for the metric uncertainties (4)
``[analysis.options]``     table     further keyword options of ``analyze``
``[model] preset``         str       preset name (this or ``file``)
``[model] file``           str       user model TOML path (this or ``preset``)
``[model] friction``       str       friction law (the preset's)
``[model] transient_s``    float     simulated time discarded before the comparison (2)
``[model.params]``         table     parameter overrides, SI
``[conditions]``           float     ``normal_force`` N or ``piston_area`` m² (× mean
                                     recorded ``brake_pressure``); ``sliding_speed`` m/s
                                     or ``friction_radius`` m (× mean ``wheel_speed``);
                                     else the recording's metadata, else the model's
``[sensor]``               float     errors added to the simulated sensors:
                                     ``noise_rms``, ``offset`` (m/s²), ``drift``
                                     (m/s²/s), ``bits``, ``full_scale`` (m/s²), ``seed``;
                                     ``match_noise`` (bool, default true unless
                                     ``noise_rms`` is given): white noise of each measured
                                     channel's own noise floor, so the stick detector
                                     meets the same noise in both
``[metrics] NAME``         float/tbl tolerance, or ``{tolerance, enabled}``; names and
                                     defaults in :data:`groanlab.validate.metrics.METRICS`;
                                     ``psd_log_spectral_distance`` also takes ``band_hz``
``[outputs]``              str       ``rrd`` file, ``report`` folder, ``results`` folder
                                     (per-recording JSON of a batch, for resuming)
=========================  ========  =====================================================
"""

from __future__ import annotations

import glob
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from groanlab.errors import GroanlabError
from groanlab.io.channels import Channel
from groanlab.validate.metrics import METRICS
from groanlab.validate.tomlcheck import (
    TomlDoc,
    check_keys,
    get_bool,
    get_int,
    get_number,
    get_str,
    get_table,
    require_number,
)

_TOP = ("recording", "format", "fs", "time_column", "channels", "analysis", "model",
        "conditions", "sensor", "metrics", "outputs")
_ANALYSIS = ("from", "to", "highpass_hz", "segments", "options")
_MODEL = ("preset", "file", "friction", "transient_s", "params")
_CONDITIONS = ("normal_force", "piston_area", "sliding_speed", "friction_radius")
_SENSOR = ("noise_rms", "offset", "drift", "bits", "full_scale", "seed", "match_noise")
_METRIC = ("tolerance", "enabled", "band_hz")
_OUTPUTS = ("rrd", "report", "results")
_CHANNEL = tuple(f.name for f in fields(Channel) if f.name != "role")

#: Default simulated time (s) discarded before the comparison window.
DEFAULT_TRANSIENT_S = 2.0
#: Default number of segments over which metric uncertainties are estimated.
DEFAULT_SEGMENTS = 4


@dataclass(frozen=True)
class MetricSetting:
    """One metric's tolerance, whether it is scored, and its options (``band_hz``)."""

    tolerance: float
    enabled: bool = True
    band_hz: tuple[float, float] | None = None


@dataclass(frozen=True)
class ModelSpec:
    """The model to run alongside: a preset or a user TOML file, law and overrides."""

    preset: str | None = None
    file: Path | None = None
    friction: str | None = None
    params: dict[str, float] = field(default_factory=dict)
    transient_s: float = DEFAULT_TRANSIENT_S

    @property
    def label(self) -> str:
        """Preset name or model file, for messages and reports."""
        return self.preset if self.preset else str(self.file)


@dataclass(frozen=True)
class ValidationSpec:
    """A checked validation spec (see the module docstring for the schema)."""

    recordings: tuple[str, ...]
    model: ModelSpec
    format: str | None = None
    fs: float | None = None
    time_column: str | None = None
    channels: dict[str, Channel] | None = None
    t_from: float | None = None
    t_to: float | None = None
    highpass_hz: float | None = None
    segments: int = DEFAULT_SEGMENTS
    analysis_options: dict[str, Any] = field(default_factory=dict)
    conditions: dict[str, float] = field(default_factory=dict)
    sensor: dict[str, float] = field(default_factory=dict)
    metrics: dict[str, MetricSetting] = field(default_factory=dict)
    rrd: Path | None = None
    report: Path | None = None
    results: Path | None = None
    source: Path | None = None
    raw: dict[str, Any] = field(default_factory=dict)

    def recording_paths(self) -> list[Path]:
        """The recordings, with globs expanded (sorted); an error if a pattern matches none."""
        paths: list[Path] = []
        for pattern in self.recordings:
            if glob.has_magic(pattern):
                found = sorted(Path(p) for p in glob.glob(pattern, recursive=True))
                if not found:
                    raise GroanlabError(f"recording pattern {pattern!r} matches no file")
                paths += found
            elif Path(pattern).is_dir():
                found = sorted(p for p in Path(pattern).iterdir()
                               if p.is_file() and not p.name.startswith("."))
                if not found:
                    raise GroanlabError(f"{pattern}: folder holds no recording")
                paths += found
            else:
                paths.append(Path(pattern))
        return paths

    def with_params(self, params: dict[str, float]) -> ValidationSpec:
        """The same spec with model parameter overrides ``params`` added."""
        model = replace(self.model, params={**self.model.params, **params})
        raw = {**self.raw, "model": {**self.raw.get("model", {}),
                                     "params": dict(model.params)}}
        return replace(self, model=model, raw=raw)


def load_spec(path: str | Path) -> ValidationSpec:
    """Read and check a validation spec TOML file.

    Parameters
    ----------
    path : path-like
        The spec. Relative paths inside it are relative to its folder.

    Raises
    ------
    GroanlabError
        If the file is missing, not TOML, or breaks the schema (the message names the
        line).
    """
    doc = TomlDoc.from_file(path)
    return _check(doc, Path(path).resolve().parent, source=Path(path), confined=_OUTPUTS)


def spec_from_dict(data: dict[str, Any], *, base_dir: str | Path = ".",
                   name: str = "validation spec",
                   confined: tuple[str, ...] = ()) -> ValidationSpec:
    """Check a spec given as a dict (the TOML structure), e.g. from the command line.

    ``confined`` names the ``[outputs]`` keys that came from a spec file: they must stay
    inside ``base_dir`` (the others are the caller's choice).
    """
    doc = TomlDoc("", name)
    doc.data = data
    return _check(doc, Path(base_dir), source=None, confined=confined)


def _merge(raw: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    out = dict(raw)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def command_line_overrides(*, model: str | None = None, friction: str | None = None,
                           params: dict[str, float] | None = None, pad: str | None = None,
                           disc: str | None = None, t_from: float | None = None,
                           t_to: float | None = None, highpass_hz: float | None = None,
                           fs: float | None = None, time_column: str | None = None,
                           rrd: str | None = None, report: str | None = None,
                           results: str | None = None) -> dict[str, Any]:
    """The spec tables for the command-line options that were given.

    ``model`` ending in ``.toml`` is a user model file, else a preset name. Paths are
    made absolute (relative to the working folder), so they mean what the user typed.
    """
    out: dict[str, Any] = {k: v for k, v in (("fs", fs), ("time_column", time_column))
                           if v is not None}

    def put(table: str, key: str, value: Any) -> None:
        if value is not None:
            out.setdefault(table, {})[key] = value

    if model is not None:
        is_file = model.lower().endswith(".toml")
        out["model"] = {"file": str(Path(model).resolve())} if is_file else {"preset": model}
    put("model", "friction", friction)
    if params:
        put("model", "params", dict(params))
    put("channels", "pad_accel", pad)
    put("channels", "disc_accel", disc)
    put("analysis", "from", t_from)
    put("analysis", "to", t_to)
    put("analysis", "highpass_hz", highpass_hz)
    for key, value in (("rrd", rrd), ("report", report), ("results", results)):
        put("outputs", key, None if value is None else str(Path(value).resolve()))
    return out


def parse_metric_names(items: list[str] | None) -> tuple[str, ...] | None:
    """``["a,b", "c"]`` (``--metrics``, repeatable) -> ``("a", "b", "c")``; None if not given.

    Raises
    ------
    GroanlabError
        An unknown name (the known ones are listed) or an empty choice.
    """
    if not items:
        return None
    names = tuple(dict.fromkeys(n.strip() for item in items for n in item.split(",")
                                if n.strip()))
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise GroanlabError(f"metrics: unknown metric {unknown[0]!r} (known: "
                            f"{', '.join(METRICS)})", parameters=("metrics",))
    if not names:
        raise GroanlabError("metrics: name at least one metric", parameters=("metrics",))
    return names


def select_metrics(spec: ValidationSpec, names: tuple[str, ...] | None) -> ValidationSpec:
    """``spec`` scoring exactly the metrics ``names`` (``--metrics``), with the spec's
    tolerances and options; ``None`` keeps the spec's ``[metrics]``."""
    if names is None:
        return spec
    chosen = {n: replace(m, enabled=n in names) for n, m in spec.metrics.items()}
    table = {n: {"tolerance": m.tolerance, "enabled": m.enabled,
                 **({"band_hz": list(m.band_hz)} if m.band_hz else {})}
             for n, m in chosen.items()}
    return replace(spec, metrics=chosen, raw={**spec.raw, "metrics": table})


def spec_for_recording(recording: str, overrides: dict[str, Any]) -> ValidationSpec:
    """The spec of the short form ``groanlab validate RECORDING --model ...``."""
    if "preset" not in overrides.get("model", {}) and "file" not in overrides.get("model", {}):
        raise GroanlabError(f"{recording}: give model PRESET (or a spec TOML file)",
                            parameters=("model",))
    return spec_from_dict({"recording": str(Path(recording).resolve()), **overrides},
                          name="command line")


def with_overrides(spec: ValidationSpec, overrides: dict[str, Any]) -> ValidationSpec:
    """``spec`` with command-line options laid over it (checked again)."""
    if not overrides:
        return spec
    model = overrides.get("model", {})
    raw = dict(spec.raw)
    if "preset" in model or "file" in model:  # a new model replaces the spec's choice
        raw["model"] = {k: v for k, v in raw.get("model", {}).items()
                        if k not in ("preset", "file")}
    base = spec.source.resolve().parent if spec.source else Path(".")
    from_file = tuple(k for k in raw.get("outputs", {}) if k not in overrides.get("outputs", {})
                      ) if spec.source else ()
    return replace(spec_from_dict(_merge(raw, overrides), base_dir=base,
                                  name=f"{spec.source or 'spec'} with command-line options",
                                  confined=from_file),
                   source=spec.source)


def _rel(base: Path, value: str) -> str:
    p = Path(value).expanduser()
    return str(p if p.is_absolute() else base / p)


#: Suffixes of output files: a folder output (report, results) must not end in one.
_FILE_SUFFIXES = (".rrd", ".html", ".json", ".xml", ".csv", ".toml", ".mcap", ".txt")


def _outputs(doc: TomlDoc, outputs: dict[str, Any], base: Path,
             confined: tuple[str, ...]) -> dict[str, Path | None]:
    """The ``[outputs]`` paths, relative to ``base``; those from a spec file (``confined``)
    must stay inside ``base``; ``rrd`` ends in ``.rrd``, the others are folders."""
    out: dict[str, Path | None] = {}
    for key in _OUTPUTS:
        value = get_str(doc, outputs, ("outputs",), key)
        if value is None:
            out[key] = None
            continue
        path = Path(_rel(base, value))
        if key in confined and not path.resolve().is_relative_to(base.resolve()):
            raise doc.error(("outputs", key), f"{key} = {value!r} leaves the spec's folder "
                            f"{base} (give paths outside it on the command line)")
        if key == "rrd" and path.suffix.lower() != ".rrd":
            raise doc.error(("outputs", key), f"rrd = {value!r} must end in .rrd")
        if key != "rrd" and (path.suffix.lower() in _FILE_SUFFIXES
                             or (path.exists() and not path.is_dir())):
            raise doc.error(("outputs", key), f"{key} = {value!r} must be a folder")
        out[key] = path
    return out


def _check(doc: TomlDoc, base: Path, *, source: Path | None,
           confined: tuple[str, ...] = ()) -> ValidationSpec:
    data = doc.data
    check_keys(doc, data, (), _TOP)
    recordings = _recordings(doc, data, base)
    channels = _channels(doc, get_table(doc, data, (), "channels"))
    analysis = get_table(doc, data, (), "analysis")
    check_keys(doc, analysis, ("analysis",), _ANALYSIS)
    a = ("analysis",)
    t_from = get_number(doc, analysis, a, "from")
    t_to = get_number(doc, analysis, a, "to")
    if t_from is not None and t_to is not None and t_to <= t_from:
        raise doc.error((*a, "to"), f"to = {t_to:g} s must be after from = {t_from:g} s")
    outputs = get_table(doc, data, (), "outputs")
    check_keys(doc, outputs, ("outputs",), _OUTPUTS)
    out = _outputs(doc, outputs, base, confined)
    return ValidationSpec(
        recordings=recordings, model=_model(doc, get_table(doc, data, (), "model"), base),
        format=get_str(doc, data, (), "format"), channels=channels,
        fs=get_number(doc, data, (), "fs", positive=True),
        time_column=get_str(doc, data, (), "time_column"),
        t_from=t_from, t_to=t_to,
        highpass_hz=get_number(doc, analysis, a, "highpass_hz", positive=True),
        segments=get_int(doc, analysis, a, "segments", DEFAULT_SEGMENTS),
        analysis_options=dict(get_table(doc, analysis, a, "options")),
        conditions=_numbers(doc, data, "conditions", _CONDITIONS),
        sensor=_sensor(doc, get_table(doc, data, (), "sensor")),
        metrics=_metrics(doc, get_table(doc, data, (), "metrics")),
        rrd=out["rrd"], report=out["report"], results=out["results"],
        source=source, raw=data)


def _recordings(doc: TomlDoc, data: dict[str, Any], base: Path) -> tuple[str, ...]:
    if "recording" not in data:
        raise GroanlabError(f"{doc.name}: 'recording' is required (a path or glob)")
    value = data["recording"]
    items = value if isinstance(value, list) else [value]
    if not items or not all(isinstance(v, str) and v.strip() for v in items):
        raise doc.error(("recording",), f"recording must be a path or a list of paths, "
                                        f"got {value!r}")
    return tuple(_rel(base, v) for v in items)


def _channels(doc: TomlDoc, table: dict[str, Any]) -> dict[str, Channel] | None:
    if not table:
        return None
    out = {}
    for role, entry in table.items():
        if not isinstance(entry, str | dict):
            raise doc.error(("channels", role), f"{role} must be a channel name or a table")
        if isinstance(entry, dict):
            check_keys(doc, entry, ("channels", role), _CHANNEL)
        try:
            out[role] = Channel.from_dict(role, entry)
        except (GroanlabError, TypeError, ValueError) as exc:
            # the line of the longest key the message names ("sensitivity unit" ...)
            named = [k for k in (entry if isinstance(entry, dict) else ())
                     if k in str(exc) or k.replace("_", " ") in str(exc)]
            path = ("channels", role, max(named, key=len)) if named else ("channels", role)
            raise GroanlabError(f"{doc.where(path)}: {exc}") from None
    return out


def _model(doc: TomlDoc, table: dict[str, Any], base: Path) -> ModelSpec:
    m = ("model",)
    check_keys(doc, table, m, _MODEL)
    preset = get_str(doc, table, m, "preset")
    file = get_str(doc, table, m, "file")
    if (preset is None) == (file is None):
        raise doc.error(m, "give exactly one of model.preset or model.file")
    params = get_table(doc, table, m, "params")
    values = {k: require_number(doc, params, (*m, "params"), k) for k in params}
    return ModelSpec(preset=preset, file=None if file is None else Path(_rel(base, file)),
                     friction=get_str(doc, table, m, "friction"), params=values,
                     transient_s=get_number(doc, table, m, "transient_s",
                                            DEFAULT_TRANSIENT_S))


def _numbers(doc: TomlDoc, data: dict[str, Any], name: str,
             known: tuple[str, ...]) -> dict[str, float]:
    table = get_table(doc, data, (), name)
    check_keys(doc, table, (name,), known)
    return {k: require_number(doc, table, (name,), k) for k in table}


def _sensor(doc: TomlDoc, table: dict[str, Any]) -> dict[str, Any]:
    path = ("sensor",)
    check_keys(doc, table, path, _SENSOR)
    out: dict[str, Any] = {k: get_number(doc, table, path, k) for k in table
                           if k not in ("bits", "seed", "match_noise")}
    for key in ("bits", "seed"):
        if key in table:
            out[key] = get_int(doc, table, path, key, 0, minimum=0 if key == "seed" else 1)
    out["match_noise"] = get_bool(doc, table, path, "match_noise", "noise_rms" not in table)
    return out


def _metrics(doc: TomlDoc, table: dict[str, Any]) -> dict[str, MetricSetting]:
    settings = {name: MetricSetting(d.tolerance) for name, d in METRICS.items()}
    check_keys(doc, table, ("metrics",), tuple(METRICS))
    for name, entry in table.items():
        path = ("metrics", name)
        if isinstance(entry, dict):
            check_keys(doc, entry, path, _METRIC)
            tol = get_number(doc, entry, path, "tolerance", METRICS[name].tolerance)
            band = entry.get("band_hz")
            if band is not None:
                ok = (name == "psd_log_spectral_distance" and isinstance(band, list)
                      and len(band) == 2 and all(isinstance(b, int | float)
                                                 and not isinstance(b, bool) for b in band)
                      and 0 <= band[0] < band[1])
                if not ok:
                    raise doc.error((*path, "band_hz"),
                                    "band_hz is [low, high] in Hz with low < high, and only "
                                    "for psd_log_spectral_distance")
                band = (float(band[0]), float(band[1]))
            settings[name] = MetricSetting(tol, get_bool(doc, entry, path, "enabled", True),
                                           band)
        else:
            settings[name] = MetricSetting(require_number(doc, table, ("metrics",), name))
        if not settings[name].tolerance >= 0:
            raise doc.error(path, f"tolerance of {name} must be >= 0")
    return settings
