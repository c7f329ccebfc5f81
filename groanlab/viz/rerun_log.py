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
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.atomic import atomic_path
from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.viz import content
from groanlab.viz.markdown import recording_markdown, validation_markdown

APPLICATION_ID = "groanlab"

#: Live targets of :func:`log_live`.
LIVE_TARGETS = ("spawn", "connect", "serve_web")


def _rr():
    import rerun as rr  # heavy: imported only when logging

    return rr


def entity_part(name: str) -> str:
    """``name`` escaped as one entity-path part (``/``, ``:``, ``<`` ... cannot split it)."""
    return _rr().escape_entity_path_part(str(name)) or "_"


def _indexes(rec: Recording, t: np.ndarray) -> list:
    """``time`` (and ``timestamp``) index columns, both rounded to the same whole ns."""
    rr = _rr()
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
    spectra : set
        Entity paths of the PSD bar charts.
    """

    def __init__(self, stream) -> None:
        self.stream = stream
        self.counts: dict[str, int] = {}
        self.ranges: dict[str, tuple[float, float]] = {}
        self.spectra: set[str] = set()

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
                  highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> dict[str, int]:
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
    color, light = content.KIND_COLORS[kind], content.FILTERED_COLORS[kind]
    used: set[str] = set()
    for part, role, chosen in (("pad", "pad_accel", pad), ("disc", "disc_accel", disc)):
        sig = content.role_signal(rec, role, channel=chosen)
        if sig is None:
            continue
        used.add(sig.name)
        log.series(f"{kind}/{part}/raw", rec, sig.t, sig.values,
            name=_series_name(kind, f"{part} raw", sig), color=color)
        filt = content.filtered(sig, highpass_hz=highpass_hz)
        if filt is not None:
            log.series(f"{kind}/{part}/filtered", rec, filt.t, filt.values,
                name=_series_name(kind, f"{part} high-pass {highpass_hz:g} Hz", filt),
                color=light)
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
    log.stream.log(f"{kind}/info", _rr().TextDocument(recording_markdown(rec, analysis),
                                                      media_type="text/markdown"), static=True)


def _log_stick(log: SeriesLog, rec: Recording, kind: str, analysis: Any,
               vel: Signal | None, used: set[str]) -> None:
    phases = content.stick_phases(rec, analysis)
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


def _log_spectra(log: SeriesLog, rec: Recording, kind: str, analysis: Any, *,
                 pad: str | None, disc: str | None) -> None:
    rr = _rr()
    for part, role, chosen in (("pad", "pad_accel", pad), ("disc", "disc_accel", disc)):
        found = content.spectrum(rec, role, analysis, channel=chosen)
        if found is None:
            continue
        f, s, _unit = found
        log.stream.log(f"{kind}/psd/{part}",
                       rr.BarChart(s, abscissa=f, color=content.KIND_COLORS[kind]), static=True)
        log.spectra.add(f"{kind}/psd/{part}")


def log_validation(stream, validation: Mapping[str, Any]) -> None:
    """Log the metric table and verdict of a validation result as a Markdown document."""
    stream.log("validation/metrics",
               _rr().TextDocument(validation_markdown(validation), media_type="text/markdown"),
               static=True)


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
    """The default layout: pad and disc panels stacked (measured over simulated),
    rel_vel and stick below; PSDs, metrics and recording info on the right.

    Every time-series view shows the whole recording: an infinite visible time range,
    and a y axis spanning all its values (the viewer does not always fit it at first).
    """
    rrb = _rr().blueprint
    whole = [rrb.VisibleTimeRange(timeline, start=rrb.TimeRangeBoundary.infinite(),
                                  end=rrb.TimeRangeBoundary.infinite())
             for timeline in ("time", "timestamp")]

    def view(prefixes: list[str], title: str):
        return rrb.TimeSeriesView(origin="/", contents=[f"{p}/**" for p in prefixes],
                                  name=title, time_ranges=whole,
                                  axis_y=_y_axis(log, prefixes))

    left = []
    for part in ("pad", "disc"):
        for kind in kinds:
            if f"{kind}/{part}/raw" in log.counts:
                left.append(view([f"{kind}/{part}"], f"{part} acceleration · {kind}"))
    for what, title in (("rel_vel", "relative velocity"), ("stick", "stick phases")):
        prefixes = [f"{kind}/{what}" for kind in kinds if _has_prefix(log, f"{kind}/{what}")]
        if prefixes:
            left.append(view(prefixes, title))
    for kind in kinds:
        if _has_prefix(log, f"{kind}/channels"):
            left.append(view([f"{kind}/channels"], f"other channels · {kind}"))
    right = []
    for part in ("pad", "disc"):
        paths = [f"{k}/psd/{part}" for k in kinds if f"{k}/psd/{part}" in log.spectra]
        if paths:
            right.append(rrb.BarChartView(origin="/", contents=paths, name=(
                f"PSD {part} acceleration ((m/s^2)^2/Hz over Hz)")))
    if has_validation:
        right.append(rrb.TextDocumentView(origin="validation/metrics", name="metrics"))
    right += [rrb.TextDocumentView(origin=f"{k}/info", name=f"{k} recording") for k in kinds]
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
            disc: str | None = None,
            highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> dict[str, int]:
    """Log recordings, analyses and validation to ``stream`` and send the blueprint.

    ``analyses`` maps ``"measured"``/``"simulated"`` to an Analysis or its dict.
    ``simulated`` is logged under ``simulated/`` whatever its metadata says; without an
    absolute start of its own it starts with the measured one, so both share the
    ``timestamp`` timeline as well as ``time``.

    Returns
    -------
    dict
        Entity path -> number of samples on the ``time`` timeline.
    """
    if measured is None and simulated is None:
        raise GroanlabError("nothing to log: give a measured and/or a simulated recording")
    analyses = analyses or {}
    log = SeriesLog(stream)
    kinds = []
    start = (measured if measured is not None else simulated).start_ns
    for kind, rec in (("measured", measured), ("simulated", simulated)):
        if rec is None:
            continue
        rec = rec.replace(synthetic=kind == "simulated",
                          start_ns=rec.start_ns if rec.start_ns is not None else start)
        kinds.append(kind)
        log_recording(log, rec, analysis=analyses.get(kind), pad=pad, disc=disc,
                      highpass_hz=highpass_hz)
    if validation is not None:
        log_validation(stream, validation)
    if start is not None:
        stream.send_recording_start_time_nanos(int(start))
    stream.send_blueprint(default_blueprint(log, kinds=kinds,
                                            has_validation=validation is not None))
    return log.counts


def new_stream(name: str | None = None):
    """A new, non-global Rerun recording stream for groanlab."""
    rr = _rr()
    stream = rr.RecordingStream(APPLICATION_ID)
    if name:
        stream.send_recording_name(str(name))
    return stream


def write_rrd(path: str | os.PathLike, *, measured: Recording | None = None,
              simulated: Recording | None = None, analyses: Mapping[str, Any] | None = None,
              validation: Mapping[str, Any] | None = None, pad: str | None = None,
              disc: str | None = None,
              highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> dict[str, int]:
    """Write recordings, analyses and validation to an ``.rrd`` file, atomically.

    The one entry point for ``--rrd FILE`` on ``view``, ``analyze``, ``simulate`` and
    ``validate``. Arguments as for :func:`log_all`.

    Returns
    -------
    dict
        Entity path -> number of samples written on the ``time`` timeline.
    """
    path = Path(path)
    if path.is_dir():
        raise GroanlabError(f"--rrd {path}: is a directory, give a file name")
    if path.suffix.lower() != ".rrd":
        raise GroanlabError(f"--rrd {path}: a Rerun recording's name must end in .rrd")
    source = (measured or simulated).meta.get("source") if (measured or simulated) else None
    with atomic_path(path) as tmp:
        stream = new_stream(Path(source).name if source else path.stem)
        stream.save(tmp)
        sent = log_all(stream, measured=measured, simulated=simulated, analyses=analyses,
                       validation=validation, pad=pad, disc=disc, highpass_hz=highpass_hz)
        stream.flush()
        stream.disconnect()
    return sent


def log_live(target: str, *, url: str | None = None, web_port: int | None = None,
             grpc_port: int | None = None, bind: str = "127.0.0.1",
             measured: Recording | None = None, simulated: Recording | None = None,
             analyses: Mapping[str, Any] | None = None,
             validation: Mapping[str, Any] | None = None, pad: str | None = None,
             disc: str | None = None,
             highpass_hz: float = content.DEFAULT_HIGHPASS_HZ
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
            raise GroanlabError(f"--connect {url}: expected rerun+http://HOST:PORT/proxy")
        stream.connect_grpc(url)
    else:
        from groanlab.viz.web_viewer import start_web_viewer

        served = start_web_viewer(bind=bind, web_port=web_port, grpc_port=grpc_port)
        stream.connect_grpc(served.grpc_url)
    try:
        counts = log_all(stream, measured=measured, simulated=simulated, analyses=analyses,
                         validation=validation, pad=pad, disc=disc, highpass_hz=highpass_hz)
        stream.flush()
    except BaseException:
        if served is not None:
            served.stop()
        raise
    return stream, served, counts
