"""Where a command's first run spends its time compiling: every numba compile, with its CPU time.

Run: ``NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/bench_compile.py demo --out DIR``
(an empty kernel cache: every kernel the command needs compiles) or ``... bench_compile.py
simulate MODEL.toml --json`` (any ``groanlab`` command line). It runs the command in
this process under numba's compile events and prints the total CPU and wall time, then
each compile (nested ones indented under the kernel that triggered them: a kernel
compiles the functions it calls but does not inline), slowest first: CPU s, wall s,
function, argument types; then the stages of :data:`STAGES` the command ran (calls,
wall and CPU seconds of this process, summed over calls; a stage's time includes the
stages it calls), e.g. where a warm ``demo`` spends its time.
"""

from __future__ import annotations

import functools
import importlib
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from numba.core import event


@dataclass
class Compile:
    """One compile: function, argument types, CPU and wall seconds, compiles inside it."""

    name: str
    args: str
    cpu_s: float = 0.0
    wall_s: float = 0.0
    inner: list[Compile] = field(default_factory=list)


class Recorder(event.Listener):
    """Numba's ``numba:compile`` events as a tree of :class:`Compile`."""

    def __init__(self) -> None:
        self.open: list[tuple[Compile, float, float]] = []
        self.top: list[Compile] = []

    def on_start(self, ev: event.Event) -> None:
        fn = ev.data["dispatcher"].py_func
        node = Compile(f"{fn.__module__}.{fn.__qualname__}", str(ev.data.get("args")))
        (self.open[-1][0].inner if self.open else self.top).append(node)
        self.open.append((node, time.process_time(), time.perf_counter()))

    def on_end(self, ev: event.Event) -> None:
        node, cpu0, wall0 = self.open.pop()
        node.cpu_s, node.wall_s = time.process_time() - cpu0, time.perf_counter() - wall0


#: ``module:function`` of each stage timed; each is looked up where its callers find it.
STAGES = ("groanlab.cli.inspect_cmd:run", "groanlab.cli.analyze:run",
          "groanlab.cli.validate:run", "groanlab.validate.compare:validate_model",
          "groanlab.validate.compare:analyse", "groanlab.engine.kernel:run",
          "groanlab.viz:write_rrd", "groanlab.viz:write_report",
          "groanlab.viz.report.render:_figures", "groanlab.cli.campaign:run")


def _timed_stages() -> dict[str, list[float]]:
    """Wrap every function of :data:`STAGES`; returns name -> [calls, wall s, CPU s]."""
    totals: dict[str, list[float]] = {}
    for stage in STAGES:
        module_name, name = stage.split(":")
        module = importlib.import_module(module_name)
        totals[stage] = [0, 0.0, 0.0]
        setattr(module, name, _timer(getattr(module, name), totals[stage]))
    return totals


def _timer(fn: Callable, total: list[float]) -> Callable:
    @functools.wraps(fn)
    def timed(*args, **kwargs):
        wall0, cpu0 = time.perf_counter(), time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            total[0] += 1
            total[1] += time.perf_counter() - wall0
            total[2] += time.process_time() - cpu0
    return timed


def _print(nodes: list[Compile], depth: int = 0) -> None:
    for node in sorted(nodes, key=lambda c: -c.cpu_s):
        print(f"{'  ' * depth}{node.cpu_s:8.2f} s CPU {node.wall_s:8.2f} s wall  {node.name}  "
              f"{node.args[:120]}")
        _print(node.inner, depth + 1)


def main(argv: list[str] | None = None) -> int:
    from groanlab.cli import main as cli_main

    argv = sys.argv[1:] if argv is None else argv
    recorder = Recorder()
    event.register("numba:compile", recorder)
    stages = _timed_stages()
    print(f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}", file=sys.stderr)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    code = cli_main(argv)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    compiled = sum(c.cpu_s for c in recorder.top)
    print(f"groanlab {' '.join(argv)}: exit {code}, {cpu:.1f} s CPU, {wall:.1f} s wall; "
          f"{len(recorder.top)} compiles triggered from Python, {compiled:.1f} s CPU of it; "
          f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}", file=sys.stderr)
    sys.stdout = sys.stderr
    _print(recorder.top)
    print("stages (calls, wall s, CPU s of this process):")
    for stage, (calls, wall_s, cpu_s) in sorted(stages.items(), key=lambda kv: -kv[1][1]):
        if calls:
            print(f"{wall_s:8.2f} s wall {cpu_s:8.2f} s CPU  x{calls:<3d} {stage}")
    return code


if __name__ == "__main__":
    sys.exit(main())
