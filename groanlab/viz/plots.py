"""Matplotlib figures for notebooks and reports.

Every function returns a :class:`matplotlib.figure.Figure` built without ``pyplot`` (no
global state, no GUI backend: it renders with Agg when saved, and Jupyter shows it
inline). Axis labels carry units; measured data are drawn in blue, simulated in red.
Long traces are drawn through a min/max envelope of a few thousand points, which looks
the same as every sample.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from groanlab.errors import GroanlabError
from groanlab.recording import Recording
from groanlab.viz import content

#: Above this many stick phases a timeline's bars are embedded as an image (a vector
#: drawing of thousands of sub-pixel bars would be megabytes of SVG).
MAX_VECTOR_PHASES = 500

_LABELS = {"pad_accel": "pad acceleration", "disc_accel": "disc acceleration",
           "rel_vel": "relative velocity", "pad_vel": "pad velocity",
           "pad_disp": "pad displacement", "friction_force": "friction force"}


def _figure(rows: int = 1, cols: int = 1, *, height: float = 2.4, width: float = 8.0,
            sharex: bool = False):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, max(height * rows, 2.6)), layout="constrained")
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axes


def _colour(kind: str) -> tuple[float, float, float]:
    return tuple(c / 255 for c in content.KIND_COLORS[kind])


def _pairs(measured: Recording | None, simulated: Recording | None,
           analyses: Mapping[str, Any] | None) -> list[tuple[str, Recording, Any]]:
    analyses = content.typed_analyses(analyses)
    pairs = [(kind, rec, analyses.get(kind)) for kind, rec in
             (("measured", measured), ("simulated", simulated)) if rec is not None]
    if not pairs:
        raise GroanlabError("nothing to plot: give a measured and/or a simulated recording")
    return pairs


def _label(role: str, unit: str) -> str:
    return f"{_LABELS.get(role, role)} ({unit or '-'})"


def time_traces(measured: Recording | None = None, simulated: Recording | None = None, *,
                roles: Sequence[str] = content.TRACE_ROLES, t_from: float | None = None,
                t_to: float | None = None, pad: str | None = None, disc: str | None = None):
    """Time traces, measured over simulated, one panel per role (shared time axis).

    Parameters
    ----------
    measured, simulated : Recording, optional
        At least one of them.
    roles : sequence of str
        Roles to draw, one panel each; roles absent from both recordings are skipped.
    t_from, t_to : float, optional
        Time window (s from the recording start).
    pad, disc : str, optional
        Channel names overriding the ``pad_accel`` / ``disc_accel`` roles.
    """
    pairs = _pairs(measured, simulated, None)
    chosen = {"pad_accel": pad, "disc_accel": disc}
    found = [(role, [(kind, content.role_signal(rec, role, channel=chosen.get(role)))
                     for kind, rec, _ in pairs]) for role in roles]
    found = [(role, [(k, s) for k, s in sigs if s is not None]) for role, sigs in found]
    found = [(role, sigs) for role, sigs in found if sigs]
    if not found:
        raise GroanlabError(f"none of the roles {', '.join(roles)} is in the recordings")
    fig, axes = _figure(len(found), sharex=True)
    for ax, (role, sigs) in zip(axes[:, 0], found):
        for kind, sig in sigs:
            sig = sig.window(t_from, t_to)
            t, x = content.envelope(sig.t, sig.values)
            ax.plot(t, x, color=_colour(kind), lw=0.8, label=f"{kind}: {sig.name}")
        ax.set_ylabel(_label(role, sigs[0][1].unit))
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    return fig


def psd_overlay(measured: Recording | None = None, simulated: Recording | None = None, *,
                analyses: Mapping[str, Any] | None = None, role: str = "pad_accel",
                channel: str | None = None, f_max: float | None = None):
    """Welch PSDs of measured and simulated on one log-scaled axis.

    Parameters
    ----------
    role : str
        Which channel's spectrum (default the pad acceleration).
    analyses : mapping, optional
        ``"measured"``/``"simulated"`` -> Analysis (or dict) whose PSD is used if it has one.
    f_max : float, optional
        Upper frequency limit of the plot (Hz).
    """
    fig, axes = _figure(height=3.2)
    ax = axes[0, 0]
    unit = ""
    for kind, rec, analysis in _pairs(measured, simulated, analyses):
        found = content.spectrum(rec, role, analysis, channel=channel)
        if found is None:
            continue
        f, s, unit = found
        keep = (s > 0) & (f > 0)
        ax.semilogy(f[keep], s[keep], color=_colour(kind), lw=1.0, label=kind)
    if not ax.lines:
        raise GroanlabError(f"no uniformly sampled {role} channel to take a spectrum of")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"PSD of {_LABELS.get(role, role)} (({unit or '-'})²/Hz)")
    if f_max is not None:
        ax.set_xlim(0, f_max)
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(alpha=0.3, which="both")
    return fig


def stick_timeline(measured: Recording | None = None, simulated: Recording | None = None, *,
                   analyses: Mapping[str, Any] | None = None):
    """Stick phases as bars on a time axis, one row per recording, breakaways marked."""
    rows = []
    for kind, rec, analysis in _pairs(measured, simulated, analyses):
        phases = content.stick_intervals(rec, analysis)
        if phases is not None:
            rows.append((kind, phases, rec.duration))
    if not rows:
        raise GroanlabError("no stick phases: neither an analysis nor a stick channel")
    fig, axes = _figure(height=0.9 * len(rows) + 1.2)
    ax = axes[0, 0]
    for y, (kind, phases, _duration) in enumerate(rows):
        spans = [(a, max(b - a, 0.0)) for a, b in phases.intervals]
        many = phases.n > MAX_VECTOR_PHASES  # thousands of bars: drawn as pixels
        ax.broken_barh(spans, (y - 0.35, 0.7), color=_colour(kind), label=f"{kind} stick",
                       rasterized=many)
        ax.plot(phases.breakaways, np.full(phases.breakaways.size, y + 0.42), "v",
                color=_colour(kind), ms=4, label=f"{kind} breakaway", rasterized=many)
    ax.set_yticks(range(len(rows)), [kind for kind, _, _ in rows])
    ax.set_ylim(-0.7, len(rows) - 0.2)
    ax.set_xlim(0, max(duration for _, _, duration in rows) or 1.0)
    ax.set_xlabel("time (s)")
    ax.set_title("stick phases (bars) and breakaways (markers)", fontsize="medium")
    ax.grid(alpha=0.3, axis="x")
    return fig


def phase_portrait(measured: Recording | None = None, simulated: Recording | None = None, *,
                   analyses: Mapping[str, Any] | None = None, t_from: float | None = None,
                   t_to: float | None = None):
    """Limit cycle: relative velocity against relative displacement (or pad velocity
    against pad displacement when ``rel_vel`` is unknown), measured and simulated."""
    fig, axes = _figure(height=4.0, width=5.5)
    ax = axes[0, 0]
    units = None
    for kind, rec, analysis in _pairs(measured, simulated, analyses):
        found = content.phase_portrait(rec, analysis)
        if found is None:
            continue
        disp, vel = (s.window(t_from, t_to) for s in found)
        _, x = content.envelope(disp.t, disp.values, max_points=20000)
        _, v = content.envelope(vel.t, vel.values, max_points=20000)
        n = min(x.size, v.size)
        ax.plot(x[:n], v[:n], color=_colour(kind), lw=0.7, label=kind)
        units = (disp.unit, vel.unit)
    if units is None:
        raise GroanlabError("no velocity channel (rel_vel, pad_vel or pad_accel) to plot")
    ax.set_xlabel(f"displacement ({units[0] or '-'})")
    ax.set_ylabel(f"velocity ({units[1] or '-'})")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(alpha=0.3)
    return fig


def bifurcation_diagram(sweep: Mapping[str, Any], *, unit: str = "",
                        section_label: str = "section value"):
    """Section values against the swept parameter (the JSON of ``groanlab bifurcation``).

    Parameters
    ----------
    sweep : mapping
        ``{"param": "F_N", "points": [{"value": 980.0, "period": 2, "section": [...]}]}``;
        aperiodic points (``"aperiodic": true``) are drawn in grey.
    unit : str
        Unit of the swept parameter.
    section_label : str
        What the section values are, with unit, e.g. ``"x1 at v_rel = 0 (m)"``.
    """
    points = sweep.get("points") or []
    if not points:
        raise GroanlabError("bifurcation sweep has no points")
    fig, axes = _figure(height=3.6)
    ax = axes[0, 0]
    for aperiodic, colour, label in ((False, "black", "periodic"),
                                     (True, "0.6", "aperiodic")):
        xs, ys = [], []
        for p in points:
            if bool(p.get("aperiodic")) == aperiodic:
                section = np.asarray(p.get("section", []), dtype=float).reshape(-1)
                xs.append(np.full(section.size, float(p["value"])))
                ys.append(section)
        if xs:
            ax.plot(np.concatenate(xs), np.concatenate(ys), color=colour,
                    marker=".", ms=1.5, ls="none", label=label)
    ax.set_xlabel(f"{sweep.get('param', 'parameter')} ({unit or '-'})")
    ax.set_ylabel(section_label)
    ax.legend(loc="upper right", fontsize="small", markerscale=6)
    ax.grid(alpha=0.3)
    return fig


def stability_map(x: np.ndarray, y: np.ndarray, stable: np.ndarray, *, x_name: str,
                  y_name: str, x_unit: str = "", y_unit: str = ""):
    """Stable and unstable regions over two parameters, with the border between them.

    Parameters
    ----------
    x, y : ndarray
        Parameter grids (1-D, lengths nx and ny).
    stable : ndarray, shape (ny, nx)
        True where the steady sliding state is stable.
    x_name, y_name, x_unit, y_unit : str
        Parameter names and units for the axis labels.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    grid = np.asarray(stable, dtype=float)
    if grid.shape != (y.size, x.size):
        raise GroanlabError(f"stability map: stable has shape {grid.shape}, expected "
                            f"({y.size}, {x.size}) for {y_name} x {x_name}")
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    fig, axes = _figure(height=4.0, width=6.0)
    ax = axes[0, 0]
    ax.pcolormesh(x, y, grid, cmap=ListedColormap(["#f4a3a3", "#a8d5a2"]), vmin=0, vmax=1,
                  shading="nearest")
    if 0 < grid.mean() < 1 and min(grid.shape) > 1:
        ax.contour(x, y, grid, levels=[0.5], colors="black", linewidths=1.2)
    ax.legend(handles=[Patch(color="#a8d5a2", label="stable"),
                       Patch(color="#f4a3a3", label="unstable"),
                       Patch(facecolor="none", edgecolor="black", label="border")],
              loc="upper right", fontsize="small")
    ax.set_xlabel(f"{x_name} ({x_unit or '-'})")
    ax.set_ylabel(f"{y_name} ({y_unit or '-'})")
    return fig


def parameter_study(values: np.ndarray, series: Mapping[str, np.ndarray], *, param: str,
                    unit: str = "", units: Mapping[str, str] | None = None):
    """Results of a parameter study: one panel per result against the parameter.

    Parameters
    ----------
    values : ndarray
        Parameter values.
    series : mapping
        Result name -> values (same length as ``values``; NaN where a run failed).
    param, unit : str
        Parameter name and unit.
    units : mapping, optional
        Result name -> unit, for the y labels.
    """
    values = np.asarray(values, dtype=float)
    if not series:
        raise GroanlabError("parameter study has no results to plot")
    units = units or {}
    fig, axes = _figure(len(series), height=2.2, sharex=True)
    for ax, (name, ys) in zip(axes[:, 0], series.items()):
        ys = np.asarray(ys, dtype=float)
        if ys.shape != values.shape:
            raise GroanlabError(f"parameter study: {name} has {ys.size} values for "
                                f"{values.size} parameter values")
        ax.plot(values, ys, "o-", ms=3, lw=1.0, color="black")
        ax.set_ylabel(f"{name} ({units.get(name) or '-'})")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(f"{param} ({unit or '-'})")
    return fig
