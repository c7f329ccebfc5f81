"""Rerun logging: measured and simulated recordings on one synchronized timeline.

Every call into ``rerun`` lives in this module (written against rerun-sdk 0.41, the
pinned range; its API moves between minor versions). Samples are sent column-wise with
``send_columns``, one call per signal, never one call per sample.

Entity layout, for ``KIND`` = ``measured`` or ``simulated``::

    KIND/pad/raw, KIND/pad/filtered      pad acceleration (m/s^2), raw and high-passed
    KIND/disc/raw, KIND/disc/filtered    disc acceleration (m/s^2)
    KIND/rel_vel                         relative sliding velocity (m/s)
    KIND/stick/state                     stick phases as a 0/1 series
    KIND/stick/breakaway                 markers at the breakaway instants
    KIND/channels/NAME                   every other channel (NAME escaped)
    KIND/psd/pad, KIND/psd/disc          Welch PSD, static bar charts over frequency (Hz)
    KIND/info                            recording summary and processing history
    validation/metrics                   metric table and verdict (Markdown, escaped)

Timelines: ``time`` (seconds from the recording start, docs/design.md "Units and signs") and, when
``rec.start_ns`` is known, ``timestamp`` (absolute, ns since the Unix epoch).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.atomic import atomic_path
from groanlab.analysis import Analysis
from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.viz import content
from groanlab.viz.content import markdown_escape
from groanlab.viz.markdown import conditions_markdown, recording_markdown, validation_markdown

APPLICATION_ID = "groanlab"

#: Live targets of :func:`log_live`.
LIVE_TARGETS = ("spawn", "connect", "serve_web")


def _rr():
    import rerun as rr  # heavy: imported only when logging

    return rr


def entity_part(name: str) -> str:
    """``name`` escaped as one entity-path part (``/``, ``:``, ``<`` ... cannot split it)."""
    return _rr().escape_entity_path_part(str(name)) or "_"


#: Latest time (s) of Rerun's int64 nanosecond time lines, with a margin for rounding.
_MAX_TIME_S = (2**63 - 2**20) / 1e9


def _indexes(rec: Recording, t: np.ndarray) -> list:
    """``time`` (and ``timestamp``) index columns, both rounded to the same whole ns."""
    rr = _rr()
    finite = t[np.isfinite(t)]
    span = max(abs(float(finite.min())), abs(float(finite.max()))) if finite.size else 0.0
    offset = abs(rec.start_ns or 0) / 1e9
    if finite.size < t.size or span + offset >= _MAX_TIME_S:
        raise GroanlabError(f"{rec.meta.get('source', 'recording')}: sample times reach "
                            f"{span:.3g} s (start {offset:.3g} s after the epoch), beyond "
                            "the viewer's nanosecond time line (+-292 years); not logged")
    scaled = t * 1e9
    np.rint(scaled, out=scaled)
    t_ns = scaled.astype(np.int64)
    del scaled
    cols = [rr.TimeColumn("time", duration=t_ns.view("timedelta64[ns]"))]
    if rec.start_ns is not None:
        stamps = t_ns + np.int64(rec.start_ns)
        cols.append(rr.TimeColumn("timestamp", timestamp=stamps.view("datetime64[ns]")))
    return cols


class SeriesLog:
    """Sends scalar series to a stream and remembers what was sent.

    Attributes
    ----------
    counts : dict
        Entity path -> number of samples sent on the ``time`` timeline.
    ranges : dict
        Entity path -> (min, max) of the finite values, for the blueprint's y axes.
    spectra : dict
        Entity path of each PSD bar chart -> unit of its channel.
    spectrograms : set
        Entity paths of the spectrogram images.
    """

    def __init__(self, stream) -> None:
        self.stream = stream
        self.counts: dict[str, int] = {}
        self.ranges: dict[str, tuple[float, float]] = {}
        self.spectra: dict[str, str] = {}
        self.spectrograms: set[str] = set()

    def series(self, path: str, rec: Recording, t: np.ndarray, values: np.ndarray, *,
               name: str, color: tuple[int, int, int], points: bool = False) -> None:
        """Send one scalar series with ``send_columns``, and its static styling.

        Parameters
        ----------
        path : str
            Entity path.
        rec : Recording
            Supplies the absolute start time for the ``timestamp`` timeline.
        t : ndarray
            Sample times (s from the recording start).
        values : ndarray
            Samples, one per time.
        name : str
            Legend name, with the unit.
        color : tuple of 3 int
            RGB colour.
        points : bool
            Markers (``SeriesPoints``) instead of a line.
        """
        rr = _rr()
        values = np.asarray(values, dtype=np.float64)
        style = (rr.SeriesPoints(colors=[color], names=[name], markers=["down"],
                                 marker_sizes=[6.0]) if points
                 else rr.SeriesLines(colors=[color], names=[name], widths=[1.5]))
        self.stream.log(path, style, static=True)
        self.stream.send_columns(path, indexes=_indexes(rec, np.asarray(t, dtype=np.float64)),
                                 columns=rr.Scalars.columns(scalars=values), strict=True)
        self.counts[path] = int(values.size)
        finite = values[np.isfinite(values)]
        if finite.size:
            self.ranges[path] = (float(finite.min()), float(finite.max()))


def _series_name(kind: str, what: str, sig: Signal) -> str:
    return f"{kind} {what} [{sig.unit or '-'}]"


def log_recording(log: SeriesLog, rec: Recording, *, analysis: Any = None, pad: str | None = None,
                  disc: str | None = None,
                  highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> None:
    """Log one recording (and its analysis) under ``measured/`` or ``simulated/``.

    Parameters
    ----------
    log : SeriesLog
        Where to log (its ``counts`` and ``ranges`` are updated).
    rec : Recording
        A measured recording, or a simulated one (``meta["synthetic"]``).
    analysis : Analysis or dict, optional
        Its analysis (stick intervals, breakaways, rel_vel, PSDs); missing parts are
        taken from the recording's own channels.
    pad, disc : str, optional
        Channel names for the pad and disc accelerations (default: by role).
    highpass_hz : float
        Cutoff of the "filtered" accelerations (Hz).
    """
    kind = content.kind_of(rec)
    color, light = content.KIND_COLORS[kind], content.SECOND_COLORS[kind]
    used: set[str] = set()
    for part, role, chosen in (("pad", "pad_accel", pad), ("disc", "disc_accel", disc)):
        sig = content.role_signal(rec, role, channel=chosen)
        if sig is None:
            continue
        used.add(sig.name)
        log.series(f"{kind}/{part}/raw", rec, sig.t, sig.values,
            name=_series_name(kind, f"{part} raw", sig), color=light)
        filt = content.filtered(sig, highpass_hz=highpass_hz)
        if filt is not None:
            log.series(f"{kind}/{part}/filtered", rec, filt.t, filt.values,
                name=_series_name(kind, f"{part} high-pass {highpass_hz:g} Hz", filt),
                color=color)
    vel = content.rel_vel_signal(rec, analysis)
    if vel is not None:
        used.add(vel.name)
        log.series(f"{kind}/rel_vel", rec, vel.t, vel.values,
            name=_series_name(kind, "rel_vel", vel), color=color)
    _log_stick(log, rec, kind, analysis, vel, used)
    for sig in rec:
        if sig.name in used or sig.n == 0:
            continue
        path = f"{kind}/channels/{entity_part(sig.name)}"
        log.series(path, rec, sig.t, sig.values, name=_series_name(kind, sig.name, sig),
                   color=light)
    _log_spectra(log, rec, kind, analysis, pad=pad, disc=disc)
    _log_spectrogram(log, rec, kind, analysis, pad=pad, highpass_hz=highpass_hz)
    log.stream.log(f"{kind}/info", _rr().TextDocument(recording_markdown(rec, analysis),
                                                      media_type="text/markdown"), static=True)


def _log_stick(log: SeriesLog, rec: Recording, kind: str, analysis: Any,
               vel: Signal | None, used: set[str]) -> None:
    phases = content.stick_intervals(rec, analysis)
    state = content.stick_state(rec, analysis, phases, base=vel)
    if phases is None or state is None:
        return
    color = content.KIND_COLORS[kind]
    if state is content.role_signal(rec, "stick"):
        used.add(state.name)  # the channel itself; else it is also shown as recorded
    log.series(f"{kind}/stick/state", rec, state.t, state.values,
               name=f"{kind} stick (1 = stick)", color=color)
    if phases.breakaways.size:
        log.series(f"{kind}/stick/breakaway", rec, phases.breakaways,
                   np.ones(phases.breakaways.size), name=f"{kind} breakaway", color=color,
                   points=True)


def _band(analysis: Analysis | None) -> tuple[float, float] | None:
    band = analysis.features.get("groan_band_hz") if analysis is not None else None
    return (float(band[0]), float(band[1])) if band else None


def _log_spectra(log: SeriesLog, rec: Recording, kind: str, analysis: Analysis | None, *,
                 pad: str | None, disc: str | None) -> None:
    """PSDs as dB bar charts over frequency (Hz), within the groan band when known."""
    rr = _rr()
    band = _band(analysis)
    for part, role, chosen in (("pad", "pad_accel", pad), ("disc", "disc_accel", disc),
                               ("microphone", "microphone", None)):
        found = content.spectrum(rec, role, analysis, channel=chosen)
        if found is None:
            continue
        f, s, unit = found
        keep = (f > 0) & (s > 0)
        if band is not None:
            keep &= (f >= band[0]) & (f <= band[1])
        if not keep.any():
            continue
        ref, _label = content.level_reference(unit)
        path = f"{kind}/psd/{part}"
        log.stream.log(path, rr.BarChart(content.to_db(s[keep], ref), abscissa=f[keep],
                                         color=content.KIND_COLORS[kind]), static=True)
        log.spectra[path] = unit


def _log_spectrogram(log: SeriesLog, rec: Recording, kind: str, analysis: Analysis | None,
                     *, pad: str | None, highpass_hz: float) -> None:
    """The spectrogram (dB) of the pad acceleration and microphone as one image each.

    Image axes: column j is the short-time window centred at ``t_j`` (the time range
    and step are in the entity's ``axes`` text document), row 0 the highest frequency
    of the band (top) and the last row the lowest; colours ``magma`` over
    :data:`~groanlab.viz.content.SPECTROGRAM_RANGE_DB` dB below the maximum.
    """
    from matplotlib import colormaps

    rr = _rr()
    band = _band(analysis)
    for part, role, chosen in (("pad", "pad_accel", pad), ("microphone", "microphone", None)):
        sig = content.role_signal(rec, role, channel=chosen)
        if sig is None or not sig.is_uniform or sig.n < 64:
            continue
        t, f, S = content.short_time_spectrum(content.filtered(sig, highpass_hz=highpass_hz)
                                              or sig)
        lo, hi = band if band is not None else (f[1], f[-1])
        keep = (f >= lo) & (f <= hi)
        if keep.sum() < 2 or t.size < 2:
            continue
        ref, label = content.level_reference(sig.unit)
        level = content.to_db(S[keep], ref)[::-1]  # highest frequency on top
        top = float(np.max(level[np.isfinite(level)])) if np.isfinite(level).any() else 0.0
        scaled = np.clip((level - top) / content.SPECTROGRAM_RANGE_DB + 1.0, 0.0, 1.0)
        rgb = (colormaps["magma"](np.nan_to_num(scaled))[..., :3] * 255).astype(np.uint8)
        path = f"{kind}/spectrogram/{part}"
        log.stream.log(path, rr.Image(rgb), static=True)
        axes = (f"# {kind} spectrogram: {markdown_escape(sig.name)}\n\n"
                f"- columns: {t.size} short-time windows centred at {t[0]:.4g} .. "
                f"{t[-1]:.4g} s (step {t[1] - t[0]:.3g} s) on the `time` timeline\n"
                f"- rows: {f[keep][-1]:.4g} Hz (top) .. {f[keep][0]:.4g} Hz (bottom), "
                f"{f[1] - f[0]:.3g} Hz apart\n"
                f"- colour: magma, {top - content.SPECTROGRAM_RANGE_DB:.1f} .. {top:.1f} dB "
                f"re {label}/Hz\n")
        log.stream.log(f"{path}/axes", rr.TextDocument(axes, media_type="text/markdown"),
                       static=True)
        log.spectrograms.add(path)


def log_validation(stream, validation: Mapping[str, Any] | None, *,
                   measured: Recording | None = None, simulated: Recording | None = None,
                   analysis: Analysis | None = None) -> None:
    """Log the verdict and metric table (``validation/metrics``, with a validation) and the
    conditions, parameters and settings (``validation/conditions``) as Markdown."""
    rr = _rr()
    if validation is not None:
        stream.log("validation/metrics",
                   rr.TextDocument(validation_markdown(validation), media_type="text/markdown"),
                   static=True)
    stream.log("validation/conditions",
               rr.TextDocument(conditions_markdown(measured, validation, analysis, simulated),
                               media_type="text/markdown"), static=True)


def _y_axis(log: SeriesLog, prefixes: list[str]):
    """A y axis spanning every value logged under ``prefixes`` (5 % margin), or None."""
    spans = [r for path, r in log.ranges.items()
             if any(path == p or path.startswith(p + "/") for p in prefixes)]
    if not spans:
        return None
    lo, hi = min(r[0] for r in spans), max(r[1] for r in spans)
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
    return _rr().blueprint.archetypes.ScalarAxis(range=(lo - pad, hi + pad))


def default_blueprint(log: SeriesLog, *, kinds: list[str], has_validation: bool):
    """The default layout: one view per channel with measured and simulated overlaid
    (high-passed accelerations), relative velocity and stick phases below, the raw traces
    in tabs; PSDs (dB), spectrograms, metrics, conditions and recording info on the right.

    Every time-series view shows the whole recording: an infinite visible time range,
    and a y axis spanning all its values (the viewer does not always fit it at first).
    """
    rrb = _rr().blueprint
    whole = [rrb.VisibleTimeRange(timeline, start=rrb.TimeRangeBoundary.infinite(),
                                  end=rrb.TimeRangeBoundary.infinite())
             for timeline in ("time", "timestamp")]

    def view(paths: list[str], title: str):
        return rrb.TimeSeriesView(origin="/", contents=[f"{p}/**" for p in paths] + paths,
                                  name=title, time_ranges=whole, axis_y=_y_axis(log, paths))

    left, raw = [], []
    for part in ("pad", "disc"):
        shown = [(f"{k}/{part}/filtered" if f"{k}/{part}/filtered" in log.counts
                  else f"{k}/{part}/raw") for k in kinds if f"{k}/{part}/raw" in log.counts]
        if shown:
            left.append(view(shown, f"{part} acceleration · " + " vs ".join(
                p.split("/")[0] for p in shown)))
        raw += [view([f"{k}/{part}/raw"], f"{part} raw · {k}") for k in kinds
                if f"{k}/{part}/raw" in log.counts]
    for what, title in (("rel_vel", "relative velocity"), ("stick", "stick phases")):
        prefixes = [f"{kind}/{what}" for kind in kinds if _has_prefix(log, f"{kind}/{what}")]
        if prefixes:
            left.append(view(prefixes, title + " · " + " vs ".join(
                p.split("/")[0] for p in prefixes)))
    raw += [view([f"{k}/channels"], f"other channels · {k}") for k in kinds
            if _has_prefix(log, f"{k}/channels")]
    if raw:
        left.append(rrb.Tabs(*raw, name="raw and other channels"))
    right = []
    for part in ("pad", "disc", "microphone"):
        paths = [f"{k}/psd/{part}" for k in kinds if f"{k}/psd/{part}" in log.spectra]
        if paths:
            _, label = content.level_reference(log.spectra[paths[0]])
            right.append(rrb.BarChartView(origin="/", contents=paths, name=(
                f"PSD {part} (dB re {label}/Hz over Hz)")))
    images = [rrb.Spatial2DView(origin=path, name=f"spectrogram {path.split('/')[-1]} · "
                                f"{path.split('/')[0]} (time →, frequency ↑)")
              for path in sorted(log.spectrograms)]
    if images:
        right.append((rrb.Horizontal if len(images) <= 2 else rrb.Tabs)(
            *images, name="spectrograms"))
    texts = ([rrb.TextDocumentView(origin="validation/metrics", name="metrics")]
             if has_validation else [])
    texts.append(rrb.TextDocumentView(origin="validation/conditions",
                                      name="conditions, model, settings"))
    texts += [rrb.TextDocumentView(origin=f"{k}/info", name=f"{k} recording") for k in kinds]
    right.append(rrb.Tabs(*texts, name="text"))
    layout = rrb.Horizontal(rrb.Vertical(*left), rrb.Vertical(*right), column_shares=[3, 2])
    return rrb.Blueprint(layout, rrb.TimePanel(state="collapsed", timeline="time",
                                       play_state="paused"),
                         rrb.SelectionPanel(state="collapsed"),
                         rrb.BlueprintPanel(state="collapsed"))


def _has_prefix(log: SeriesLog, prefix: str) -> bool:
    return any(p == prefix or p.startswith(prefix + "/") for p in log.counts)


def log_all(stream, *, measured: Recording | None = None, simulated: Recording | None = None,
            analyses: Mapping[str, Any] | None = None,
            validation: Mapping[str, Any] | None = None, pad: str | None = None,
            disc: str | None = None, highpass_hz: float = content.DEFAULT_HIGHPASS_HZ,
            blueprint_path: str | os.PathLike | None = None) -> dict[str, int]:
    """Log recordings, analyses and validation to ``stream`` and send the blueprint
    (also saved to ``blueprint_path``, an ``.rbl`` file, when given).

    ``analyses`` maps ``"measured"``/``"simulated"`` to an Analysis or its dict.
    ``simulated`` is logged under ``simulated/`` whatever its metadata says; without an
    absolute start of its own it starts with the measured one, so both share the
    ``timestamp`` timeline as well as ``time``.

    Returns
    -------
    dict
        Entity path -> number of samples on the ``time`` timeline.
    """
    main = measured if measured is not None else simulated
    if main is None:
        raise GroanlabError("nothing to log: give a measured and/or a simulated recording")
    analyses = content.typed_analyses(analyses)
    log = SeriesLog(stream)
    kinds = []
    start = main.start_ns
    for kind, rec in (("measured", measured), ("simulated", simulated)):
        if rec is None:
            continue
        rec = rec.replace(synthetic=kind == "simulated",
                          start_ns=rec.start_ns if rec.start_ns is not None else start)
        kinds.append(kind)
        log_recording(log, rec, analysis=analyses.get(kind), pad=pad, disc=disc,
                      highpass_hz=highpass_hz)
    log_validation(stream, validation, measured=measured, simulated=simulated,
                   analysis=analyses.get("measured") or analyses.get("simulated"))
    if start is not None:
        stream.send_recording_start_time_nanos(int(start))
    blueprint = default_blueprint(log, kinds=kinds, has_validation=validation is not None)
    stream.send_blueprint(blueprint)
    if blueprint_path is not None:
        save_blueprint(blueprint, blueprint_path)
    return log.counts


def save_blueprint(blueprint, path: str | os.PathLike) -> Path:
    """Write ``blueprint`` to an ``.rbl`` file (``--blueprint FILE.rbl``), atomically."""
    path = Path(path)
    if path.suffix.lower() != ".rbl":
        raise GroanlabError(f"--blueprint {path}: a Rerun blueprint's name must end in .rbl")
    with atomic_path(path) as tmp:
        blueprint.save(APPLICATION_ID, tmp)
    return path


def new_stream(name: str | None = None):
    """A new, non-global Rerun recording stream for groanlab."""
    rr = _rr()
    stream = rr.RecordingStream(APPLICATION_ID)
    if name:
        stream.send_recording_name(str(name))
    return stream


@dataclass(frozen=True)
class RrdFile:
    """An ``.rrd`` file :func:`write_rrd` wrote and what went into it.

    Attributes
    ----------
    path : Path
        The file.
    entities : mapping
        Entity path -> number of samples written on the ``time`` timeline.
    """

    path: Path
    entities: Mapping[str, int]

    @property
    def samples(self) -> int:
        """Samples written over all entities."""
        return sum(self.entities.values())

    def to_dict(self) -> dict[str, Any]:
        """``{"path", "entities": {entity: samples}, "samples"}``."""
        return {"path": str(self.path), "entities": dict(self.entities),
                "samples": self.samples}


def write_rrd(path: str | os.PathLike, *, measured: Recording | None = None,
              simulated: Recording | None = None, analyses: Mapping[str, Any] | None = None,
              validation: Mapping[str, Any] | None = None, pad: str | None = None,
              disc: str | None = None, highpass_hz: float = content.DEFAULT_HIGHPASS_HZ,
              blueprint_path: str | os.PathLike | None = None) -> RrdFile:
    """Write recordings, analyses and validation to an ``.rrd`` file, atomically.

    The one entry point for ``--rrd FILE`` on ``view``, ``analyze``, ``simulate`` and
    ``validate``. Arguments as for :func:`log_all`.

    Returns
    -------
    RrdFile
        The path and, per entity path, the samples written on the ``time`` timeline.
    """
    path = Path(path)
    if path.is_dir():
        raise GroanlabError(f"path {path}: is a directory, give a file name",
                            parameters=("path",))
    if path.suffix.lower() != ".rrd":
        raise GroanlabError(f"path {path}: a Rerun recording's name must end in .rrd",
                            parameters=("path",))
    main = measured if measured is not None else simulated
    source = main.meta.get("source") if main is not None else None
    with atomic_path(path) as tmp:
        stream = new_stream(Path(source).name if source else path.stem)
        stream.save(tmp)
        sent = log_all(stream, measured=measured, simulated=simulated, analyses=analyses,
                       validation=validation, pad=pad, disc=disc, highpass_hz=highpass_hz,
                       blueprint_path=blueprint_path)
        stream.flush()
        stream.disconnect()
    return RrdFile(path, sent)


#: Where Rerun's SDK connects without a URL (its viewer's default gRPC address).
DEFAULT_VIEWER_URL = "rerun+http://127.0.0.1:9876/proxy"


def _check_listening(url: str, timeout_s: float = 3.0) -> None:
    """Refuse ``--connect URL`` when nothing accepts a TCP connection at its host:port
    (the SDK would retry, print its own log lines and fail at exit)."""
    import socket
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(url.replace("rerun+", "", 1).replace("rerun://", "http://", 1))
        host, port = parts.hostname or "127.0.0.1", parts.port or 9876
    except ValueError as exc:
        raise GroanlabError(f"--connect {url}: not a viewer address ({exc})") from None
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        raise GroanlabError(f"--connect {url}: no viewer listening at {host}:{port} "
                            f"({exc.strerror or exc}); start one with `rerun`") from None


def log_live(target: str, *, url: str | None = None, web_port: int | None = None,
             grpc_port: int | None = None, bind: str = "127.0.0.1",
             measured: Recording | None = None, simulated: Recording | None = None,
             analyses: Mapping[str, Any] | None = None,
             validation: Mapping[str, Any] | None = None, pad: str | None = None,
             disc: str | None = None, highpass_hz: float = content.DEFAULT_HIGHPASS_HZ,
             blueprint_path: str | os.PathLike | None = None
             ) -> tuple[Any, Any, dict[str, int]]:
    """Log to a live viewer: ``"spawn"`` a native one, ``"connect"`` to ``url``, or
    ``"serve_web"`` the bundled web viewer (HTTP on ``web_port``, default 9090, reading
    from a gRPC server on ``grpc_port``, default 9876, both bound to ``bind``, default
    loopback; :func:`groanlab.viz.web_viewer.start_web_viewer`). Other arguments as for
    :func:`log_all`.

    Returns
    -------
    stream, served, counts
        The stream, for ``serve_web`` the running
        :class:`~groanlab.viz.web_viewer.WebViewer` (stop it when done; else None),
        and entity path -> samples logged.
    """
    if target not in LIVE_TARGETS:
        raise GroanlabError(f"unknown live target {target!r} (known: {', '.join(LIVE_TARGETS)})")
    src = (measured or simulated)
    stream = new_stream(Path(src.meta.get("source") or "recording").name if src else None)
    served = None
    if target == "spawn":
        stream.spawn()
    elif target == "connect":
        if url is not None and not url.startswith(("rerun://", "rerun+http://", "rerun+https://")):
            raise GroanlabError(f"url {url}: expected rerun+http://HOST:PORT/proxy",
                                parameters=("url",))
        _check_listening(url or DEFAULT_VIEWER_URL)
        stream.connect_grpc(url)
    else:
        from groanlab.viz.web_viewer import start_web_viewer

        served = start_web_viewer(bind=bind, web_port=web_port, grpc_port=grpc_port)
        stream.connect_grpc(served.grpc_url)
    try:
        counts = log_all(stream, measured=measured, simulated=simulated, analyses=analyses,
                         validation=validation, pad=pad, disc=disc, highpass_hz=highpass_hz,
                         blueprint_path=blueprint_path)
        stream.flush()
    except BaseException:
        if served is not None:
            served.stop()
        raise
    return stream, served, counts
