"""One recording of a campaign: read, analyse (and validate), summarise as store rows.

:func:`analyse_recording` is the function the campaign maps over its recordings (in a
local process pool or on Dask workers): it never raises for a bad recording — the row
then holds ``error`` (the one-line message) — and returns the warnings it saw, for the
caller to print with the file's name.
"""

from __future__ import annotations

import json
import platform
import resource
import warnings
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from groanlab.campaign.conditions import channel_conditions, metadata_conditions
from groanlab.errors import GroanlabError

#: Analysis features copied into the store (analysis key = column).
FEATURES = ("groan", "groan_confidence", "groan_frequency_hz", "stick_slip_frequency_hz",
            "burst_rate_hz", "level_rms_m_s2", "level_rms_g", "stick_fraction",
            "n_stick_phases", "r200", "spectral_centroid_hz", "spl_db")
#: Episode keys of the analysis copied into episodes.parquet.
EPISODE_KEYS = ("start_s", "end_s", "n_cycles", "stick_slip_frequency_hz", "stick_fraction",
                "rms")


@dataclass(frozen=True)
class CampaignSettings:
    """What every recording of one campaign run is analysed with.

    Attributes
    ----------
    out : str
        The store folder (reports and .rrd files go below it).
    fingerprint : str
        Hash of everything here that changes a result (part of the resume key).
    options : dict
        Analysis options (:data:`groanlab.analysis.OPTIONS`) and ``highpass_hz``.
    spec : ValidationSpec or None
        Validate against this model too (``verdict``).
    report, rrd : bool
        Also write each recording's HTML report / Rerun .rrd.
    """

    out: str
    fingerprint: str
    options: dict[str, Any] = field(default_factory=dict)
    spec: Any = None
    report: bool = False
    rrd: bool = False


@dataclass(frozen=True)
class Task:
    """One recording to analyse: its file, store name and resume key (``to_dict()``)."""

    path: str
    name: str
    key: dict[str, str] | None


def warm_up() -> None:
    """Import what analysing a recording needs (the readers and the analysis).

    A worker does it once, on its first recording, unless it was forked from a process
    that had done it (:func:`groanlab.campaign.run.run_campaign` calls it before it
    starts local processes) or it ran this first (``distributed.Client.run(warm_up)``).
    """
    import groanlab.analysis
    import groanlab.io  # noqa: F401


def software() -> dict[str, str]:
    """Versions written into every row."""
    import numpy
    import scipy

    from groanlab import __version__

    return {"groanlab_version": __version__, "python_version": platform.python_version(),
            "numpy_version": numpy.__version__, "scipy_version": scipy.__version__}


def _peak_rss_bytes() -> int:
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def _base_row(task: Task) -> dict[str, Any]:
    key = task.key or {}
    return {"path": task.name, "content_hash": key.get("content_sha256"),
            "resume_key": key.get("digest"),
            "analysed_at": datetime.now(UTC).isoformat(timespec="seconds"),
            **software()}


def _safe_name(name: str) -> str:
    from groanlab.viz.report import report_dir

    return report_dir("/", name).name


def _outputs(task: Task, settings: CampaignSettings, rec, analysis, outcome) -> dict[str, str]:
    """Write the recording's report and .rrd when asked; their paths relative to the store."""
    written: dict[str, str] = {}
    out = Path(settings.out)
    pair = ({"measured": outcome.measured, "simulated": outcome.simulated,
             "analyses": outcome.analyses, "validation": outcome.result} if outcome
            else {"measured": rec, "analyses": {"measured": analysis}})
    if settings.report:
        from groanlab.viz import write_report

        folder = out / "reports" / _safe_name(task.name)
        write_report(folder, title=task.name, **pair)
        written["report"] = (folder / "report.html").relative_to(out).as_posix()
    if settings.rrd:
        from groanlab.viz import write_rrd

        path = out / "rrd" / f"{_safe_name(task.name)}.rrd"
        write_rrd(path, **pair, highpass_hz=settings.options.get("highpass_hz", 2.0))
        written["rrd"] = path.relative_to(out).as_posix()
    return written


def _validate(task: Task, spec):
    from dataclasses import replace

    from groanlab.validate.compare import validate_model

    return validate_model(replace(spec, recordings=(task.path,)), recording=Path(task.path))


def _analysed(task: Task, settings: CampaignSettings) -> tuple[dict, list[dict]]:
    from groanlab.analysis import DEFAULT_HIGHPASS_HZ, analyze
    from groanlab.io import read

    rec = read(task.path)
    options = dict(settings.options)
    highpass = options.pop("highpass_hz", DEFAULT_HIGHPASS_HZ)
    analysis = analyze(rec, highpass_hz=highpass, **options)
    data = analysis.to_dict()
    outcome = _validate(task, settings.spec) if settings.spec is not None else None
    stated = [("metadata", metadata_conditions(rec.meta.get("conditions"))),
              ("channels", channel_conditions(rec))]
    row = {k: data.get(k) for k in FEATURES}
    s = data["settings"]
    t_from, t_to = s.get("t_from"), s.get("t_to")
    row.update(format=rec.meta.get("format"), start_ns=rec.meta.get("start_ns"),
               fs_hz=s.get("fs"), n_episodes=len(data["episodes"]),
               duration_s=(t_to - t_from) if t_from is not None and t_to is not None
               else None,
               verdict=outcome.result["verdict"] if outcome else None,
               file_conditions=json.dumps([[src, v] for src, v in stated if v]),
               warnings=list(data["warnings"]),
               **_outputs(task, settings, rec, analysis, outcome))
    episodes = [{"path": task.name, "episode_index": i, **{k: ep.get(k) for k in EPISODE_KEYS}}
                for i, ep in enumerate(data["episodes"])]
    return row, episodes


def analyse_recording(task: Task, settings: CampaignSettings) -> dict[str, Any]:
    """Analyse one recording; a bad one is an error row, never an exception.

    Returns
    -------
    dict
        ``{"row": store row, "episodes": [episode rows], "warnings": [str],
        "internal_error": bool, "peak_rss_bytes": int}`` (the worker process's peak
        resident memory so far).
    """
    row = _base_row(task)
    episodes: list[dict] = []
    internal = False
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        try:
            found, episodes = _analysed(task, settings)
            row.update(found)
        except GroanlabError as exc:
            row["error"] = " ".join(str(exc).split()) or type(exc).__name__
        except MemoryError:
            row["error"] = f"{task.name}: out of memory while analysing it"
        except Exception as exc:  # a bug on this recording: an error row, the others go on
            row["error"] = (f"internal error {type(exc).__name__}: "
                            f"{' '.join(str(exc).split())}")
            internal = True
    said = [" ".join(str(w.message).split()) for w in seen]
    row["warnings"] = list(dict.fromkeys([*row.get("warnings", []), *said]))
    return {"row": row, "episodes": episodes, "warnings": row["warnings"],
            "internal_error": internal, "peak_rss_bytes": _peak_rss_bytes()}
