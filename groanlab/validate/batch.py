"""Batch validation: many recordings against one model, in parallel, resumable.

:func:`validate_batch` validates every recording of a spec (globs and folders expanded)
with :func:`groanlab._util.parallel.parallel_map` (a local process pool, or a Dask cluster
with ``scheduler="tcp://HOST:PORT"``). With a results folder each recording's result is
stored there atomically as ``<stem>-<hash>.json`` as soon as it is done, with its
resume key (:mod:`groanlab._util.content_key`: sha256 of the recording's bytes, the spec's
fingerprint, groanlab's version). A re-run with the same folder reuses a stored result
only when all three are unchanged (an interrupted batch resumes); a recording whose
content changed, a changed spec (model, parameters, tolerances ...) or another groanlab
recomputes. A recording that cannot be validated (bad file, missing channel) is reported
as ``"verdict": "error"`` with its message; one that raises an internal error (a bug) is
an ``"error"`` row naming it and the exception, not stored (a re-run retries it); the
others go on either way.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from groanlab._util.atomic import atomic_open
from groanlab._util.content_key import ResumeKey, matches, resume_key
from groanlab._util.jsonable import to_jsonable
from groanlab._util.parallel import parallel_map
from groanlab.errors import GroanlabError
from groanlab.validate.compare import Validation, validate_model
from groanlab.validate.spec import ValidationSpec

#: ``reporter(validation, report_root) -> folder``: writes one recording's report.
Reporter = Callable[[Validation, Path], Path]

#: Version of the stored per-recording result files; bump when their meaning changes.
RESULT_VERSION = 2


def spec_fingerprint(spec: ValidationSpec) -> str:
    """A hash of everything in the spec that changes a result (not the recording list)."""
    raw = {k: v for k, v in spec.raw.items() if k not in ("recording", "outputs")}
    resolved = {"model": str(spec.model), "metrics": str(sorted(spec.metrics.items())),
                "channels": str(spec.channels), "raw": raw, "version": RESULT_VERSION}
    text = json.dumps(to_jsonable(resolved), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def result_path(results: Path, recording: Path) -> Path:
    """Where the result of ``recording`` is stored in the folder ``results``."""
    digest = hashlib.sha256(str(Path(recording).resolve()).encode()).hexdigest()[:10]
    return Path(results) / f"{Path(recording).stem}-{digest}.json"


def recording_key(recording: Path, fingerprint: str) -> ResumeKey | None:
    """The resume key of ``recording`` under the spec ``fingerprint`` (None: unreadable)."""
    from groanlab import __version__

    return resume_key(recording, fingerprint, __version__)


def _stored(path: Path, key: ResumeKey | None) -> dict[str, Any] | None:
    if key is None:
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if matches(data, key) else None


def _error_row(recording: Path, message: str) -> dict[str, Any]:
    from groanlab import __version__

    return {"verdict": "error", "error": " ".join(message.split()),
            "recording": {"path": str(recording)}, "metrics": {},
            "software": {"groanlab": __version__}}


def validate_one(recording: Path, *, spec: ValidationSpec, results: Path | None,
                 fingerprint: str, reporter: Reporter | None = None) -> dict[str, Any]:
    """Validate one recording of a batch; errors become an ``"error"`` verdict.

    Stores the result with its resume key (taken before the recording is read) in
    ``results`` (atomically; not for an internal error) and, when the spec names a
    report folder and a ``reporter`` is given, calls ``reporter(outcome, folder)``,
    which writes the recording's report inside that folder and returns where (reports
    live in a higher layer: groanlab.viz).
    """
    key = recording_key(recording, fingerprint)
    one = replace(spec, recordings=(str(recording),))
    store = results is not None
    try:
        outcome = validate_model(one, recording=recording)
        result = dict(outcome.result)
        if spec.report is not None and reporter is not None:
            result["report"] = str(reporter(outcome, Path(spec.report)))
    except GroanlabError as exc:
        result = _error_row(recording, str(exc))
    except Exception as exc:  # a bug on this recording: reported, the batch goes on
        result = _error_row(recording, f"{recording}: internal error "
                                       f"{type(exc).__name__}: {exc}")
        result["internal_error"] = True
        store = False
    result["spec_fingerprint"] = fingerprint
    result["resume_key"] = None if key is None else key.to_dict()
    result = to_jsonable(result)
    if store and results is not None:
        with atomic_open(result_path(results, recording), "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=1, allow_nan=False)
    return result


@dataclass(frozen=True)
class BatchRow:
    """One line of the batch summary.

    Attributes
    ----------
    path : str or None
        The recording.
    verdict : str
        ``"pass"``, ``"fail"``, ``"undecided"`` or ``"error"``.
    failed, undecided : tuple of str
        Metrics that failed or could not be decided.
    error : str or None
        Why the recording could not be validated.
    resumed : bool
        Its result was reused from the results folder.
    """

    path: str | None
    verdict: str
    failed: tuple[str, ...]
    undecided: tuple[str, ...]
    error: str | None
    resumed: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the attributes by name (``failed`` and ``undecided`` as lists)."""
        return {"path": self.path, "verdict": self.verdict, "failed": list(self.failed),
                "undecided": list(self.undecided), "error": self.error,
                "resumed": self.resumed}


def summary_row(result: Mapping[str, Any], *, resumed: bool) -> BatchRow:
    """One line of the batch summary from a recording's result."""
    return BatchRow(result.get("recording", {}).get("path"), result["verdict"],
                    tuple(result.get("failed", [])), tuple(result.get("undecided", [])),
                    result.get("error"), resumed)


@dataclass(frozen=True)
class BatchSummary:
    """A batch validation (:func:`validate_batch`).

    Attributes
    ----------
    verdict : str
        :func:`batch_verdict` of the rows: ``"pass"`` only when every recording passes.
    recordings : tuple of BatchRow
        One per recording, in the spec's order.
    results : tuple of dict
        The full result of each recording (the JSON stored in the results folder).
    n_resumed : int
        Results reused from the results folder.
    """

    verdict: str
    recordings: tuple[BatchRow, ...]
    results: tuple[dict[str, Any], ...]
    n_resumed: int

    @property
    def n_recordings(self) -> int:
        """Recordings in the batch."""
        return len(self.recordings)

    def count(self, verdict: str) -> int:
        """Recordings with ``verdict``."""
        return sum(1 for r in self.recordings if r.verdict == verdict)

    @property
    def n_pass(self) -> int:
        """Recordings that passed."""
        return self.count("pass")

    @property
    def n_fail(self) -> int:
        """Recordings that failed."""
        return self.count("fail")

    @property
    def n_undecided(self) -> int:
        """Recordings with an undecided verdict."""
        return self.count("undecided")

    @property
    def n_error(self) -> int:
        """Recordings that could not be validated."""
        return self.count("error")

    def to_dict(self) -> dict[str, Any]:
        """``{"verdict", "n_recordings", "n_pass", "n_fail", "n_undecided", "n_error",
        "n_resumed", "recordings": [rows], "results": [full results]}``."""
        return {"verdict": self.verdict, "n_recordings": self.n_recordings,
                "n_pass": self.n_pass, "n_fail": self.n_fail,
                "n_undecided": self.n_undecided, "n_error": self.n_error,
                "n_resumed": self.n_resumed,
                "recordings": [r.to_dict() for r in self.recordings],
                "results": list(self.results)}


def batch_verdict(verdicts: list[str]) -> str:
    """``"pass"`` when every recording passes; ``"fail"`` if one fails or could not be
    validated; else ``"undecided"``."""
    if all(v == "pass" for v in verdicts):
        return "pass"
    return "undecided" if all(v in ("pass", "undecided") for v in verdicts) else "fail"


def validate_batch(spec: ValidationSpec, *, results: str | Path | None = None,
                   scheduler: Any = None, workers: int | None = None,
                   progress: str | None = "validate",
                   reporter: Reporter | None = None) -> BatchSummary:
    """Validate every recording of ``spec`` against its model.

    Parameters
    ----------
    spec : ValidationSpec
        One model and settings; ``recordings`` may hold globs and folders.
    results : path, optional
        Folder of per-recording results (default the spec's ``[outputs] results``);
        makes the batch resumable.
    scheduler, workers, progress
        As for :func:`groanlab._util.parallel.parallel_map`.
    reporter : callable, optional
        ``reporter(validation, report_root) -> folder`` writes one recording's report
        into its own folder under the spec's report folder and returns it (picklable: a
        module-level function).

    Returns
    -------
    BatchSummary
        One row and one full result per recording; the verdict (:func:`batch_verdict`)
        is ``"pass"`` only when every recording passes.
    """
    paths = spec.recording_paths()
    folder = Path(results) if results is not None else spec.results
    fingerprint = spec_fingerprint(spec)
    done: dict[int, dict[str, Any]] = {}
    if folder is not None:
        for i, path in enumerate(paths):
            stored = _stored(result_path(folder, path), recording_key(path, fingerprint))
            if stored is not None:
                done[i] = stored
    todo = [i for i in range(len(paths)) if i not in done]
    fresh = parallel_map(functools.partial(validate_one, spec=spec, results=folder,
                                           fingerprint=fingerprint, reporter=reporter),
                         [paths[i] for i in todo], scheduler=scheduler, workers=workers,
                         progress=progress)
    everything = {**done, **dict(zip(todo, fresh, strict=True))}
    ordered = [everything[i] for i in range(len(paths))]
    rows = tuple(summary_row(r, resumed=i in done) for i, r in enumerate(ordered))
    return BatchSummary(batch_verdict([r.verdict for r in rows]), rows, tuple(ordered),
                        len(done))
