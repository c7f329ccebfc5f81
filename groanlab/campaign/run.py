"""Run a campaign: analyse what changed, keep what did not, write the store and overview.

:func:`run_campaign` decides per recording from the resume key
(:mod:`groanlab._util.content_key`: sha256 of the file's bytes, the settings' fingerprint,
groanlab's version) whether its stored row still holds: unchanged files are skipped
(a ``touch`` changes nothing), changed ones re-analysed, removed ones dropped from the
store. The work goes through :func:`groanlab._util.parallel.parallel_map` (local processes by
default, a Dask cluster with ``scheduler="tcp://HOST:PORT"``), one recording per task,
so a worker's memory is bounded by one decoded recording plus a constant.
Conditions (side table > pattern > metadata > channels) are merged for every row on each
run, so a new pattern or side table needs no re-analysis.
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
import warnings
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from groanlab._util.content_key import ResumeKey, resume_key
from groanlab._util.parallel import parallel_map
from groanlab.campaign.conditions import Pattern, merge_conditions, side_row
from groanlab.campaign.inputs import Found
from groanlab.campaign.record import CampaignSettings, Task, analyse_recording, warm_up
from groanlab.campaign.store import (
    EPISODE_COLUMNS,
    RECORDING_COLUMNS,
    SCHEMA_VERSION,
    file_conditions,
    read_store,
    write_store,
)
from groanlab.errors import DataQualityWarning

#: Threads hashing files (hashlib releases the GIL while reading and hashing).
HASH_THREADS = 4


@dataclass(frozen=True)
class CampaignResult:
    """What one campaign run did.

    Attributes
    ----------
    out : Path
        The store folder.
    rows : tuple of dict
        The store's recording rows, in stop order.
    analysed, unchanged, removed : tuple of str
        Store names analysed in this run, reused from the store, dropped from it.
    peak_worker_rss_bytes : int or None
        Largest peak resident memory of a worker process that analysed (bytes).
    elapsed_s : float
        Wall time of the run (s).
    files : dict
        Name -> path of what was written.
    """

    out: Path
    rows: tuple[dict[str, Any], ...]
    analysed: tuple[str, ...]
    unchanged: tuple[str, ...]
    removed: tuple[str, ...]
    peak_worker_rss_bytes: int | None
    elapsed_s: float
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def errors(self) -> list[dict[str, str]]:
        """``[{"path", "error"}]`` of the recordings that could not be analysed."""
        return [{"path": r["path"], "error": r["error"]} for r in self.rows if r.get("error")]

    @property
    def verdicts(self) -> dict[str, int]:
        """Count of each validation verdict (empty without a model)."""
        out: dict[str, int] = {}
        for r in self.rows:
            if r.get("verdict") is not None:
                out[r["verdict"]] = out.get(r["verdict"], 0) + 1
        return out

    @property
    def exit_code(self) -> int:
        """0 all analysed (and every validation passed), 1 a validation failed or was
        undecided, 2 a recording could not be analysed (bad input)."""
        if self.errors:
            return 2
        return 1 if any(v != "pass" for v in self.verdicts) else 0

    def to_dict(self) -> dict[str, Any]:
        n_groan = sum(1 for r in self.rows if r.get("groan"))
        minutes = self.elapsed_s / 60.0
        return {"out": str(self.out), "schema_version": SCHEMA_VERSION,
                "n_recordings": len(self.rows), "n_analysed": len(self.analysed),
                "n_unchanged": len(self.unchanged), "n_removed": len(self.removed),
                "n_error": len(self.errors), "n_groan": n_groan, "verdicts": self.verdicts,
                "exit_code": self.exit_code, "elapsed_s": self.elapsed_s,
                "recordings_per_minute": (len(self.analysed) / minutes
                                          if self.analysed and minutes > 0 else None),
                "peak_worker_rss_bytes": self.peak_worker_rss_bytes,
                "analysed": list(self.analysed), "removed": list(self.removed),
                "errors": self.errors, "files": {k: str(v) for k, v in self.files.items()}}


def settings_fingerprint(options: Mapping[str, Any], spec: Any, *, report: bool,
                         rrd: bool) -> str:
    """A hash of everything that changes a recording's row (not its conditions)."""
    spec_part = None
    if spec is not None:
        from groanlab.validate.batch import spec_fingerprint

        spec_part = spec_fingerprint(spec)
    text = json.dumps({"options": {k: repr(v) for k, v in sorted(options.items())},
                       "spec": spec_part, "report": report, "rrd": rrd,
                       "schema": SCHEMA_VERSION}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _keys(paths: tuple[Path, ...], fingerprint: str) -> list[ResumeKey | None]:
    from groanlab import __version__

    with ThreadPoolExecutor(HASH_THREADS) as pool:
        return list(pool.map(lambda p: resume_key(p, fingerprint, __version__), paths))


def _reusable(row: dict[str, Any] | None, key: ResumeKey | None) -> bool:
    return (row is not None and key is not None and row.get("resume_key") == key.digest
            and not str(row.get("error") or "").startswith("internal error"))


def with_conditions(row: dict[str, Any], *, pattern: Pattern | None,
                    side: Mapping[str, Mapping[str, Any]] | None) -> dict[str, Any]:
    """The row's fixed columns plus its conditions merged by precedence."""
    fixed = {k: row.get(k) for k in RECORDING_COLUMNS}
    name = row["path"]
    matched = pattern.match(name) if pattern is not None else None
    if pattern is not None and matched is None:
        fixed["warnings"] = list(dict.fromkeys([*(fixed.get("warnings") or []),
                                                f"does not match --pattern {pattern.text}"]))
    sources = [("side", side_row(side, name) if side else {}), ("pattern", matched or {}),
               *file_conditions(row)]
    return {**fixed, **merge_conditions(sources)}


def _stop_order(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    ordered = sorted(rows, key=lambda r: (r.get("start_ns") is None, r.get("start_ns") or 0,
                                          r["path"]))
    return [{**r, "stop_index": i} for i, r in enumerate(ordered)]


def run_campaign(found: Found, out: str | Path, *, pattern: Pattern | None = None,
                 side: Mapping[str, Mapping[str, Any]] | None = None, spec: Any = None,
                 options: Mapping[str, Any] | None = None, report: bool = False,
                 rrd: bool = False, scheduler: Any = None, workers: int | None = None,
                 progress: str | None = "campaign") -> CampaignResult:
    """Analyse a campaign's recordings into the results store in ``out``.

    Parameters
    ----------
    found : Found
        The recordings (:func:`groanlab.campaign.inputs.find_recordings`).
    out : path-like
        Store folder: ``recordings.parquet``, ``episodes.parquet``; reports and .rrd
        files below it. An existing store there is resumed.
    pattern, side
        File-name pattern (:func:`~groanlab.campaign.conditions.compile_pattern`) and
        side table (:func:`~groanlab.campaign.conditions.side_table`) of conditions.
    spec : ValidationSpec, optional
        Also validate each recording against this model (``verdict``).
    options : mapping, optional
        Analysis options (``groanlab.analysis.OPTIONS``, ``highpass_hz``).
    report, rrd : bool
        Also write each recording's HTML report / Rerun .rrd.
    scheduler, workers, progress
        As for :func:`groanlab._util.parallel.parallel_map` (a progress bar with ETA).

    Returns
    -------
    CampaignResult
        Warnings of the analysed recordings are issued as ``DataQualityWarning`` naming
        the file.
    """
    start = time.perf_counter()
    out = Path(out)
    options = dict(options or {})
    fingerprint = settings_fingerprint(options, spec, report=report, rrd=rrd)
    old_rows, old_episodes = read_store(out)
    stored = {r["path"]: r for r in old_rows}
    names = [found.name_of(p) for p in found.paths]
    keys = _keys(found.paths, fingerprint)
    keep = {n for n, k in zip(names, keys, strict=True) if _reusable(stored.get(n), k)}
    tasks = [Task(str(p), n, None if k is None else k.to_dict())
             for p, n, k in zip(found.paths, names, keys, strict=True) if n not in keep]
    settings = CampaignSettings(out=str(out.resolve()), fingerprint=fingerprint, options=options,
                        spec=spec, report=report, rrd=rrd)
    if scheduler in (None, "processes") and len(tasks) > 1:
        warm_up()  # once here: the forked workers inherit the imports
    # one recording per task: a recording takes about a second, a task's round trip a
    # millisecond; the last recordings spread over every worker and the bar counts each
    fresh = parallel_map(functools.partial(analyse_recording, settings=settings), tasks,
                         scheduler=scheduler, workers=workers, progress=progress,
                         chunksize=1)
    for result in fresh:
        for message in result["warnings"]:
            warnings.warn(f"{result['row']['path']}: {message}", DataQualityWarning,
                          stacklevel=2)
    rows = [stored[n] for n in names if n in keep] + [r["row"] for r in fresh]
    rows = _stop_order([with_conditions(r, pattern=pattern, side=side) for r in rows])
    episodes = [e for e in old_episodes if e["path"] in keep]
    episodes += [e for r in fresh for e in r["episodes"]]
    episodes.sort(key=lambda e: (e["path"], e["episode_index"]))
    files = write_store(out, rows, [{k: e.get(k) for k in EPISODE_COLUMNS} for e in episodes])
    rss = [r["peak_rss_bytes"] for r in fresh]
    return CampaignResult(out=out, rows=tuple(rows),
                          analysed=tuple(t.name for t in tasks),
                          unchanged=tuple(n for n in names if n in keep),
                          removed=tuple(sorted(set(stored) - set(names))),
                          peak_worker_rss_bytes=max(rss) if rss else None,
                          elapsed_s=time.perf_counter() - start, files=files)
