"""How the engine's kernels are compiled: LLVM's loop vectorizer off for the integration.

The integration's loops run over the model's states and contacts: 2 to a few dozen
elements, their counts known only at run time in the kernel for every shape. The loop
vectorizer gives each such loop a vector body, a scalar remainder and the run-time checks
that choose between them; for these trip counts that is code to compile that rarely
runs. :func:`install` (called once by :mod:`groanlab.engine.loop`, before its kernels)
turns the vectorizer off while numba compiles a function of :data:`NOT_VECTORIZED` (the
loop, the methods' steps: every loop is a short one), and leaves it as numba's default
for everything else, the contact functions (stick gains, mode settling) among them, which
run faster vectorized. The machine code computes the same floating-point operations in
the same order either way (no fast-math: the vectorizer only widens independent
element-wise operations), so results are identical to the last bit; figures in
docs/engine.md, design decisions.
"""

from __future__ import annotations

from numba.core import config, event

#: Modules whose functions compile without LLVM's loop vectorizer.
NOT_VECTORIZED = frozenset({"groanlab.engine.loop", "groanlab.engine.dopri",
                            "groanlab.engine.rodas", "groanlab.engine.dop853"})


class _VectorizerSwitch(event.Listener):
    """Sets numba's ``LOOP_VECTORIZE`` for each compile by the compiled function's module
    (nested compiles of callees restore the caller's setting when they end)."""

    def __init__(self) -> None:
        self.saved: list[int] = []

    def on_start(self, ev: event.Event) -> None:
        module = getattr(ev.data["dispatcher"].py_func, "__module__", "")
        self.saved.append(config.LOOP_VECTORIZE)
        if module in NOT_VECTORIZED:
            config.LOOP_VECTORIZE = 0

    def on_end(self, ev: event.Event) -> None:
        config.LOOP_VECTORIZE = self.saved.pop()


_INSTALLED: list[_VectorizerSwitch] = []


def install() -> None:
    """Register the switch with numba's compile events (once per process)."""
    if not _INSTALLED:
        _INSTALLED.append(_VectorizerSwitch())
        event.register("numba:compile", _INSTALLED[0])
