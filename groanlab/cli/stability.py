"""``groanlab stability PRESET``: linear stability of steady sliding, modes, Hurwitz test.

::

    groanlab stability PRESET [--set NAME=VALUE ...] [--friction LAW] [--rho R]
                       [--map P1=A:B:N P2=A:B:N] [-o FILE.png] [--json]

Without ``--map``: eigenvalues, damped natural frequencies, damping ratios and the
Liénard–Chipart conditions of the sliding system and of the stuck system. With
``--map``: a grid of verdicts over two parameters (``rho`` = the friction slope at steady
sliding may be one of them) and its border; ``-o`` draws it.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from groanlab.cli.common import add_model_args, emit, fmt, parse_range, parse_sets, save_figure

if TYPE_CHECKING:
    from groanlab.dynamics.stability import StabilityMap

HELP = "linear stability of steady sliding: eigenvalues, frequencies, Hurwitz, stability maps"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``PRESET``, ``--set``, ``--friction``, ``--rho``, ``--map``, ``-o``."""
    add_model_args(p)
    p.add_argument("--rho", type=float, metavar="R",
                   help="friction slope dmu/dv_rel at steady sliding (s/m) instead of the law's")
    p.add_argument("--map", nargs=2, metavar="P=A:B:N",
                   help="stability map over two parameters, e.g. d1=0:100:51 rho=-0.5:0.1:61")
    p.add_argument("-o", "--output", metavar="FILE.png", help="plot of the map (with --map)")


def _modes(part: Mapping[str, Any]) -> list[str]:
    lines = []
    for f, zeta, lam in zip(part["natural_frequencies_hz"], part["damping_ratios"],
                            part["mode_eigenvalues"]):
        lines.append(f"    {fmt(f, 'Hz'):>12}  damping ratio {fmt(zeta):>9}  "
                     f"lambda = {lam.real:.5g} {lam.imag:+.5g}j 1/s")
    return lines


def human_point(data: Mapping[str, Any]) -> str:
    """Readable summary of one steady state."""
    hurwitz = data["hurwitz"]
    lines = [f"{data['model']}: steady sliding is {data['verdict']}"
             + ("" if data["hurwitz_agrees"] else
                f" (Hurwitz test says {hurwitz['verdict']}: the point is on the border)"),
             "  sliding modes:", *_modes(data),
             f"  Lienard-Chipart ({hurwitz['zero_roots']} zero root(s) factored out):"]
    for c in hurwitz["conditions"]:
        lines.append(f"    {c['name']:>4} = {c['value']:.6g}  {'pass' if c['pass'] else 'FAIL'}")
    stuck = data["stuck"]
    lines += [f"  stuck system ({len(stuck['eigenvalues']) // 2} DOF): {stuck['verdict']}",
              *_modes(stuck)]
    return "\n".join(lines)


def human_map(data: Mapping[str, Any]) -> str:
    """Readable summary of a stability map."""
    p1, p2 = data["params"]
    stable = data["stable"]
    n_stable = sum(sum(row) for row in stable)
    total = len(stable) * len(stable[0])
    return "\n".join([
        f"{data['model']}: stability map over {p1} x {p2} ({total} points)",
        f"  stable points        {n_stable} of {total}",
        f"  border points        {len(data['border'])}",
        f"  Hurwitz = eigenvalues {'yes' if data['agree'] else 'NO'}"])


def run(args: argparse.Namespace) -> int:
    """Analyse one steady state or a grid; print, and plot with ``-o``."""
    import numpy as np

    from groanlab.dynamics.stability import stability, stability_map
    from groanlab.errors import GroanlabError
    from groanlab.models import preset

    model = preset(args.preset, friction=args.friction, **parse_sets(args.params))
    if args.map is None:
        if args.output:
            raise GroanlabError("-o draws a stability map: give --map P1=A:B:N P2=A:B:N")
        emit(args, stability(model, rho=args.rho).to_dict(), human_point)
        return 0
    (n1, a1, b1, k1), (n2, a2, b2, k2) = (parse_range(item) for item in args.map)
    if args.rho is not None:
        raise GroanlabError("--rho with --map: put rho on an axis of the map instead")
    result = stability_map(model, (n1, np.linspace(a1, b1, k1)), (n2, np.linspace(a2, b2, k2)))
    data = result.to_dict()
    if args.output:
        _plot(result, args.output)
        data["plot"] = args.output
    emit(args, data, human_map)
    return 0


def _plot(result: StabilityMap, path: str) -> None:
    from groanlab.viz.plots import stability_map as draw

    (x, y), (x_name, y_name) = result.values, result.params
    save_figure(draw(x, y, result.stable.T, x_name=x_name, y_name=y_name), path)
