"""The report's figures: overview, zoomed overlays, dB spectra, third octaves, spectrograms.

Each function returns a :class:`PanelFigure`: the matplotlib figure (no pyplot) and the
panels and channels it draws, from which the report writes its ``data-panels`` and
``data-channels`` attributes and its caption, so the caption cannot say something the
figure does not show. Measured data are blue, simulated red; levels are in dB
(:func:`groanlab.viz.content.level_reference`: re (1 µm/s²)² for acceleration, ISO 1683;
re (20 µPa)² for sound pressure).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.errors import GroanlabError
from groanlab.recording import Recording, Signal
from groanlab.signal.octave import band_edges, band_powers
from groanlab.viz import content
from groanlab.viz.spectrogram import spectrogram_levels
from groanlab.viz.zoom import ZoomWindow

level_reference, to_db = content.level_reference, content.to_db

_LABELS = {"pad_accel": "pad acceleration", "disc_accel": "disc acceleration",
           "rel_vel": "relative velocity", "friction_force": "friction force",
           "microphone": "sound pressure"}


@dataclass(frozen=True)
class PanelFigure:
    """A figure with what it shows.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure; its panel axes are ``panel_axes`` (colour bars excluded).
    panels : tuple of str
        Title of each panel, in drawing order.
    channels : tuple of str
        Every channel drawn, as ``"measured: NAME"`` / ``"simulated: NAME"``.
    """

    figure: Any
    panels: tuple[str, ...]
    channels: tuple[str, ...]

    @property
    def panel_axes(self) -> list:
        """The axes of the panels (one per entry of ``panels``)."""
        return [ax for ax in self.figure.axes if ax.get_label() != "<colorbar>"]

    def to_dict(self) -> dict[str, Any]:
        """``{"panels": [...], "channels": [...]}``."""
        return {"panels": list(self.panels), "channels": list(self.channels)}


@dataclass(frozen=True)
class Margins:
    """Room around and between a figure's panels (inches): tick labels, axis labels,
    titles, colour bars.

    Fixed rather than measured: a layout engine (constrained or tight) lays out every
    tick label and text of a figure before drawing it, which was half the CPU time of a
    report's figures; the report's figures have few enough kinds of labels that fixed
    room fits them all.
    """

    left: float = 1.0
    right: float = 0.2
    top: float = 0.35
    bottom: float = 0.55
    hspace: float = 0.35
    wspace: float = 0.3


def _figure(rows: int, cols: int = 1, *, height: float = 2.2, width: float = 8.0,
            sharex: bool | str = False, margins: Margins = Margins()):
    from matplotlib.figure import Figure

    fig_height = max(height * rows, 2.4)
    fig = Figure(figsize=(width, fig_height))
    m = margins
    panel_height = (fig_height - m.top - m.bottom - (rows - 1) * m.hspace) / rows
    panel_width = (width - m.left - m.right - (cols - 1) * m.wspace) / cols
    fig.subplots_adjust(left=m.left / width, right=1 - m.right / width,
                        bottom=m.bottom / fig_height, top=1 - m.top / fig_height,
                        hspace=m.hspace / panel_height, wspace=m.wspace / panel_width)
    return fig, fig.subplots(rows, cols, sharex=sharex, squeeze=False)


def _plain_log_ticks(axis) -> None:
    """Tick labels of a log axis as plain numbers (``20``, ``100``, ``1000``), not
    mathtext powers of ten, which matplotlib parses for every new label."""
    from matplotlib.ticker import LogFormatter

    axis.set_major_formatter(LogFormatter())
    axis.set_minor_formatter(LogFormatter(labelOnlyBase=False))


def _colour(kind: str) -> tuple[float, float, float]:
    return tuple(c / 255 for c in content.KIND_COLORS[kind])


def _pairs(recordings: Mapping[str, Recording | None]) -> list[tuple[str, Recording]]:
    found = [(k, r) for k, r in recordings.items() if r is not None]
    if not found:
        raise GroanlabError("nothing to draw: give a measured and/or a simulated recording")
    return found


def overview(recordings: Mapping[str, Recording | None], zoom: ZoomWindow, *,
             highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> PanelFigure:
    """The whole record of the pad acceleration (else the friction force) as its min/max
    envelope (the bursts), measured over simulated, with the zoom window shaded."""
    fig, axes = _figure(1, height=1.6)
    ax = axes[0, 0]
    drawn = []
    pairs = _pairs(recordings)
    role = next((r for r in ("pad_accel", "friction_force")
                 if any(content.role_signal(rec, r) is not None for _, rec in pairs)), None)
    for kind, rec in pairs if role is not None else ():
        sig = content.role_signal(rec, role)
        if sig is None:
            continue
        shown = (content.filtered(sig, highpass_hz=highpass_hz) if role == "pad_accel"
                 else None) or sig
        t, x = content.envelope(shown.t, shown.values, max_points=1600)
        lo, hi = t[0::2], np.maximum(x[0::2], x[1::2])
        ax.fill_between(lo, np.minimum(x[0::2], x[1::2]), hi, color=_colour(kind),
                        alpha=0.55 if kind == "measured" else 0.35, lw=0, label=kind)
        drawn.append(f"{kind}: {sig.name}")
        unit = sig.unit
    if not drawn:
        raise GroanlabError("no pad acceleration or friction force to draw an overview of")
    ax.axvspan(zoom.t_from, zoom.t_to, color="0.2", alpha=0.18, lw=0, label="zoom window")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"({unit or '-'})")
    title = f"overview: {_LABELS[role]} envelope, whole record"
    ax.set_title(title, fontsize="medium")
    ax.legend(loc="upper right", fontsize="small", ncol=3)
    ax.margins(x=0)
    return PanelFigure(fig, (title,), tuple(drawn))


#: Points of a trace over the zoom window at most (a min/max envelope beyond: two per
#: pixel column of a report figure); a zoom of a few cycles stays sample for sample.
TRACE_POINTS = 1600


def zoom_traces(recordings: Mapping[str, Recording | None], analyses: Mapping[str, Any],
                zoom: ZoomWindow, *, roles: Sequence[str] = content.TRACE_ROLES,
                highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> PanelFigure:
    """Measured and simulated traces overlaid over the zoom window, one panel per role,
    and the stick intervals of each as bars in a last panel."""
    pairs = _pairs(recordings)
    rows = []
    for role in roles:
        sigs = [(kind, _trace(rec, role, analyses.get(kind), highpass_hz))
                for kind, rec in pairs]
        sigs = [(k, s) for k, s in sigs if s is not None]
        if sigs:
            rows.append((role, sigs))
    sticks = [(kind, content.stick_intervals(rec, analyses.get(kind))) for kind, rec in pairs]
    sticks = [(k, s) for k, s in sticks if s is not None]
    if not rows:
        raise GroanlabError(f"none of the roles {', '.join(roles)} is in the recordings")
    fig, axes = _figure(len(rows) + bool(sticks), height=1.9, sharex=True)
    panels, drawn = [], []
    for ax, (role, sigs) in zip(axes[:, 0], rows):
        for kind, sig in sigs:
            part = sig.window(zoom.t_from, zoom.t_to)
            t, x = content.envelope(part.t, part.values, max_points=TRACE_POINTS)
            ax.plot(t, x, color=_colour(kind), lw=1.0, label=kind)
            drawn.append(f"{kind}: {sig.name}")
        title = _LABELS.get(role, role)
        ax.set_title(title, fontsize="small", loc="left")
        ax.set_ylabel(f"({sigs[0][1].unit or '-'})")
        ax.legend(loc="upper right", fontsize="x-small", ncol=2)
        ax.grid(alpha=0.3)
        panels.append(title)
    if sticks:
        ax = axes[-1, 0]
        for y, (kind, stick) in enumerate(sticks):
            spans = [(max(a, zoom.t_from), min(b, zoom.t_to) - max(a, zoom.t_from))
                     for a, b in stick.intervals if b > zoom.t_from and a < zoom.t_to]
            ax.broken_barh(spans, (y - 0.35, 0.7), color=_colour(kind))
        ax.set_yticks(range(len(sticks)), [k for k, _ in sticks])
        ax.set_ylim(-0.6, len(sticks) - 0.4)
        ax.set_title("stick intervals", fontsize="small", loc="left")
        panels.append("stick intervals")
    axes[-1, 0].set_xlim(zoom.t_from, zoom.t_to)
    axes[-1, 0].set_xlabel("time (s)")
    return PanelFigure(fig, tuple(panels), tuple(dict.fromkeys(drawn)))


def _trace(rec: Recording, role: str, analysis: Any, highpass_hz: float) -> Signal | None:
    """The signal drawn for ``role``: accelerations high-passed (offsets removed), the
    analysis's relative velocity, else the channel as recorded."""
    if role == "rel_vel":
        return content.rel_vel_signal(rec, analysis)
    sig = content.role_signal(rec, role)
    if sig is not None and role.endswith("_accel"):
        return content.filtered(sig, highpass_hz=highpass_hz) or sig
    return sig


def psd_db(recordings: Mapping[str, Recording | None], analyses: Mapping[str, Any], *,
           role: str = "pad_accel", band_hz: tuple[float, float] | None = None,
           marker_hz: Mapping[str, float] | None = None) -> PanelFigure:
    """PSDs in dB on a log-frequency axis, limited to ``band_hz`` (whole range without),
    with a vertical marker at each ``marker_hz`` (kind -> groan frequency, Hz)."""
    fig, axes = _figure(1, height=3.0)
    ax = axes[0, 0]
    drawn, unit = [], ""
    for kind, rec in _pairs(recordings):
        found = content.spectrum(rec, role, analyses.get(kind))
        if found is None:
            continue
        f, s, unit = found
        ref, _ = level_reference(unit)
        keep = (f > 0) & (s > 0)
        if band_hz is not None:
            keep &= (f >= band_hz[0]) & (f <= band_hz[1])
        shown_f, shown_db = content.log_envelope(f[keep], to_db(s[keep], ref))
        ax.semilogx(shown_f, shown_db, color=_colour(kind), lw=1.0, label=kind)
        drawn.append(f"{kind}: {content.role_signal(rec, role).name}")
    if not drawn:
        raise GroanlabError(f"no uniformly sampled {_LABELS.get(role, role)} to take a "
                            "spectrum of")
    for kind, f0 in (marker_hz or {}).items():
        if f0 is not None and math.isfinite(f0):
            ax.axvline(f0, color=_colour(kind), ls="--", lw=1.0,
                       label=f"{kind} groan frequency {f0:.4g} Hz")
    if band_hz is not None:
        ax.set_xlim(*band_hz)
    _plain_log_ticks(ax.xaxis)
    _, ref_label = level_reference(unit)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"PSD (dB re {ref_label}/Hz)")
    title = (f"PSD of the {_LABELS.get(role, role)}"
             + (f", {band_hz[0]:g}-{band_hz[1]:g} Hz" if band_hz is not None else ", full band"))
    ax.set_title(title, fontsize="medium")
    ax.legend(loc="best", fontsize="small")
    ax.grid(alpha=0.3, which="both")
    return PanelFigure(fig, (title,), tuple(drawn))


def third_octave_levels(f: np.ndarray, S: np.ndarray, band_hz: tuple[float, float]
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Mid-band frequencies (Hz) and band powers (unit²) of the IEC 61260 base-10 third
    octaves with mid-band frequencies in ``band_hz`` (the bands of the PSD metric)."""
    centres, lower, upper = band_edges(max(band_hz[0], f[1]), band_hz[1], fraction=3)
    return centres, band_powers(f, S, lower, upper)


def third_octaves(recordings: Mapping[str, Recording | None], analyses: Mapping[str, Any], *,
                  band_hz: tuple[float, float], role: str = "pad_accel") -> PanelFigure:
    """Third-octave band levels (dB re 1 unit²), measured and simulated side by side."""
    fig, axes = _figure(1, height=3.0, margins=Margins(bottom=0.9))  # labels on end
    ax = axes[0, 0]
    drawn, found_any = [], []
    for kind, rec in _pairs(recordings):
        found = content.spectrum(rec, role, analyses.get(kind))
        if found is None:
            continue
        f, s, unit = found
        centres, powers = third_octave_levels(f, s, band_hz)
        found_any.append((kind, centres, powers, unit))
        drawn.append(f"{kind}: {content.role_signal(rec, role).name}")
    if not found_any:
        raise GroanlabError(f"no {_LABELS.get(role, role)} spectrum for third octaves")
    width = 0.8 / len(found_any)
    for i, (kind, centres, powers, unit) in enumerate(found_any):
        ref, ref_label = level_reference(unit)
        x = np.arange(centres.size) + (i - (len(found_any) - 1) / 2) * width
        ax.bar(x, to_db(powers, ref), width=width, color=_colour(kind), label=kind)
    centres = found_any[0][1]
    ax.set_xticks(range(centres.size), [f"{c:.3g}" for c in centres], rotation=90,
                  fontsize="x-small")
    ax.set_xlabel("third-octave mid-band frequency (Hz)")
    ax.set_ylabel(f"band level (dB re {ref_label})")
    title = f"third-octave levels of the {_LABELS.get(role, role)}"
    ax.set_title(title, fontsize="medium")
    ax.legend(loc="best", fontsize="small")
    ax.grid(alpha=0.3, axis="y")
    return PanelFigure(fig, (title,), tuple(drawn))


def spectrograms(recordings: Mapping[str, Recording | None], *,
                 band_hz: tuple[float, float],
                 roles: Sequence[str] = ("pad_accel", "microphone"),
                 highpass_hz: float = content.DEFAULT_HIGHPASS_HZ) -> PanelFigure:
    """Spectrograms (dB) of the pad acceleration (and microphone), one column per kind."""
    pairs = _pairs(recordings)
    grid = []
    for role in roles:
        row = [(kind, content.role_signal(rec, role)) for kind, rec in pairs]
        row = [(k, s, spectrogram_levels(s, band_hz=band_hz, highpass_hz=highpass_hz))
               for k, s in row if s is not None]
        row = [(k, s, levels) for k, s, levels in row if levels is not None]
        if row:
            grid.append((role, row))
    if not grid:
        raise GroanlabError("no uniformly sampled pad acceleration for a spectrogram")
    cols = max(len(row) for _, row in grid)
    # colour bars and their labels right of each column, time labels under each row
    fig, axes = _figure(len(grid), cols, height=2.6, sharex="col",
                        margins=Margins(right=0.85, wspace=1.4, hspace=0.6))
    panels, drawn = [], []
    for r, (role, row) in enumerate(grid):
        for c, (kind, sig, levels) in enumerate(row):
            ax = axes[r, c]
            lo, hi = levels.range_db
            mesh = ax.pcolormesh(levels.t, levels.f, levels.level, shading="nearest",
                                 cmap="magma", vmin=lo, vmax=hi, rasterized=True)
            fig.colorbar(mesh, ax=ax, label=f"dB re {levels.reference}/Hz", pad=0.01)
            title = f"{kind} {_LABELS.get(role, role)}"
            ax.set_title(title, fontsize="small", loc="left")
            ax.set_ylabel("frequency (Hz)")
            ax.set_xlabel("time (s)")
            panels.append(title)
            drawn.append(f"{kind}: {sig.name}")
        for c in range(len(row), cols):
            axes[r, c].set_visible(False)
            axes[r, c].remove()
    return PanelFigure(fig, tuple(panels), tuple(drawn))


def phase_portrait(recordings: Mapping[str, Recording | None], analyses: Mapping[str, Any],
                   zoom: ZoomWindow) -> PanelFigure:
    """Limit cycle over the zoom window: relative velocity against relative displacement
    (detrended), or pad velocity against pad displacement without ``rel_vel``."""
    fig, axes = _figure(1, height=3.6, width=5.0)
    ax = axes[0, 0]
    drawn, units = [], None
    for kind, rec in _pairs(recordings):
        found = content.phase_portrait(rec, analyses.get(kind))
        if found is None:
            continue
        disp, vel = (s.window(zoom.t_from, zoom.t_to) for s in found)
        n = min(disp.n, vel.n)
        ax.plot(disp.values[:n], vel.values[:n], color=_colour(kind), lw=0.8, label=kind)
        drawn.append(f"{kind}: {found[1].name}")
        units = (disp.unit, vel.unit)
    if units is None:
        raise GroanlabError("no velocity channel (rel_vel, pad_vel or pad_accel) to plot")
    ax.set_xlabel(f"displacement ({units[0] or '-'})")
    ax.set_ylabel(f"velocity ({units[1] or '-'})")
    # displacements of micrometres: a power of ten beside the axis, not 0.000125 per tick
    # (side by side, such labels run into each other; stacked on the y axis they do not)
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4), useMathText=False)
    title = "phase portrait over the zoom window"
    ax.set_title(title, fontsize="medium")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(alpha=0.3)
    return PanelFigure(fig, (title,), tuple(drawn))
