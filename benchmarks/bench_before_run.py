"""Ensembles and sweeps on today's engine beside the engine before ``kernel.run``.

The engine before its one entry point (commit ``BEFORE``, the parent of the commit that
added ``engine.kernel.run``) is taken from git history into a temporary folder as the
package ``groanlab_before`` and run in the same process as today's, alternately, on the
same settings, one thread and one worker, best of three; it prints CPU ms per run
(ensemble) or wall seconds (sweep), the ratio and how far the results agree.

Run: ``python benchmarks/bench_before_run.py [--runs 64] [--values 200]`` from a git
checkout (the first run of each side compiles or loads its kernels before the clock).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from types import ModuleType

import numba
import numpy as np

import groanlab

#: The parent of the commit that added ``engine.kernel.run``.
BEFORE = "baabcbe^"
FRICTION = {"mu_k": 0.4, "xi": 2.0 / 3.0, "alpha": 20.0, "sigma": 300.0}
IMPORT_NAME = re.compile(r"\bgroanlab\b(\.|$| import| as|\))", re.M)


def before_package(folder: Path) -> ModuleType:
    """``groanlab`` at :data:`BEFORE`, unpacked into ``folder`` as ``groanlab_before``."""
    repo = Path(groanlab.__file__).resolve().parents[1]
    archive = folder / "before.tar"
    subprocess.run(["git", "-C", str(repo), "archive", "-o", str(archive), BEFORE,
                    "groanlab"], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    package = folder / "groanlab_before"
    (folder / "groanlab").rename(package)
    for path in package.rglob("*.py"):
        path.write_text(IMPORT_NAME.sub(r"groanlab_before\1", path.read_text()))
    sys.path.insert(0, str(folder))
    import groanlab_before

    return groanlab_before


def best_of_three(sides: dict, run) -> tuple[dict[str, float], dict]:
    """Best of three alternate calls of ``run(side)`` per side: seconds, last results."""
    times: dict[str, list[float]] = {name: [] for name in sides}
    results = {}
    for _ in range(3):
        for name, side in sides.items():
            cpu0 = time.process_time()
            results[name] = run(side)
            times[name].append(time.process_time() - cpu0)
    return {name: min(t) for name, t in times.items()}, results


def ensemble_row(old: ModuleType, runs: int) -> None:
    """``wei-4dof`` x 2 s, F_N 300..2000 N, rtol 1e-6, on one thread."""
    values = np.linspace(300.0, 2000.0, runs)
    sides = {"today": groanlab, "before": old}
    models = {name: gl.preset("wei-4dof") for name, gl in sides.items()}

    def run(name):
        out = sides[name].simulate_ensemble(models[name], param="F_N", values=values,
                                            duration=2.0, transient=1.0, rtol=1e-6,
                                            atol=1e-10)
        features = out.features if hasattr(out, "features") else out["features"]
        return np.asarray(features["stick_slip_frequency_hz"], float)

    for name in sides:
        sides[name].simulate_ensemble(models[name], param="F_N", values=values,
                                      duration=0.01)
    cpu, freq = best_of_three({n: n for n in sides}, run)
    worst = float(np.nanmax(np.abs(freq["today"] - freq["before"]) / freq["before"]))
    print(f"ensemble, {runs} runs of wei-4dof x 2 s, one thread: today "
          f"{cpu['today'] / runs * 1e3:.2f} ms CPU per run, before "
          f"{cpu['before'] / runs * 1e3:.2f} ms: x{cpu['today'] / cpu['before']:.3f}; "
          f"stick-slip frequencies within {worst:.1e} relative")


def sweep_row(old: ModuleType, n_values: int) -> None:
    """Bifurcation sweep of the stiff 1-DOF belt over F, 3 s transient + 3 s kept."""
    from groanlab.dynamics import bifurcation as new_bif
    from groanlab.dynamics import sections as new_sec

    old_bif = __import__("groanlab_before.dynamics.bifurcation", fromlist=["x"])
    old_sec = __import__("groanlab_before.dynamics.sections", fromlist=["x"])
    values = np.linspace(8.0, 14.0, n_values)
    sides = {}
    for name, gl, bif, sec in (("today", groanlab, new_bif, new_sec),
                               ("before", old, old_bif, old_sec)):
        model = gl.preset("minimal-1dof", friction="tanh-exp", V=0.05, **FRICTION)
        settings = bif.RunSettings(duration=3.0, transient=3.0,
                                   section=sec.Section("crossing"))
        sides[name] = (bif.bifurcation, model, settings)

    def run(side):
        sweep, model, settings = side
        out = sweep(model, "F", values, settings=settings, workers=1, progress=None)
        points = out.points if hasattr(out, "points") else out["points"]
        return [np.asarray(p.section if hasattr(p, "section") else p["section"], float)
                for p in points]

    for side in sides.values():
        run(side)
    cpu, points = best_of_three(sides, run)
    worst = max((float(np.max(np.abs(a - b))) for a, b in zip(points["today"],
                 points["before"], strict=True) if a.shape == b.shape and a.size),
                default=0.0)
    print(f"bifurcation sweep, {n_values} values of the stiff 1-DOF belt, one worker: "
          f"today {cpu['today']:.3f} s CPU, before {cpu['before']:.3f} s: "
          f"x{cpu['today'] / cpu['before']:.3f}; section points within {worst:.2g} m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=64)
    parser.add_argument("--values", type=int, default=200)
    args = parser.parse_args()
    numba.set_num_threads(1)
    with tempfile.TemporaryDirectory() as folder:
        old = before_package(Path(folder))
        ensemble_row(old, args.runs)
        sweep_row(old, args.values)


if __name__ == "__main__":
    main()
