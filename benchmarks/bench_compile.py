"""Where a command's first run spends its time compiling: every numba compile, with its CPU time.

Run: ``NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/bench_compile.py demo --out DIR``
(an empty kernel cache: every kernel the command needs compiles) or ``... bench_compile.py
simulate MODEL.toml --json`` (any ``groanlab`` command line). It runs the command in
this process under numba's compile events and prints the total CPU and wall time, then
each compile (nested ones indented under the kernel that triggered them: a kernel
compiles the functions it calls but does not inline), slowest first: CPU s, wall s,
function, argument types.
"""

from __future__ import annotations

import os
import sys
import time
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
    return code


if __name__ == "__main__":
    sys.exit(main())
