"""Under ``ulimit -v 2 GB`` a run answers (issue 18, classes 9 and 12): a result, or
exit 2 with one ``error:`` line naming the input and the limit; never exit 3, never
LLVM's SIGABRT, no stall (CPU time, user + system of the child, within 60 s).

What made such runs die or stall is set right under a limit
(:mod:`groanlab._util.address_space`): pyarrow's mimalloc reserved more than 1 GiB of
the address space at its first allocation, and LLVM then aborted (SIGABRT) when numba
loaded or compiled a kernel in what was left."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from groanlab._util import address_space
from groanlab._util.address_space import CompileLimitError, check_headroom

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "recordings" / "rig_caliper_disc_csv.toml"
LIMIT = 2 * 10**9
#: A limit that leaves less than a compile takes once validate reaches the engine's
#: kernel (about 1.04 GB of address space in use there).
SHORT_LIMIT = 13 * 10**8
#: CPU seconds (user + system) within which a limited run must answer; a cold compile of
#: the engine's kernel (no stall, but minutes of CPU on a loaded machine) gets more.
ANSWER_CPU_S = 60.0
COMPILE_CPU_S = 600.0


def _validate_limited(cwd: Path, limit: int = LIMIT, **env: str
                      ) -> tuple[subprocess.CompletedProcess, float]:
    """``groanlab validate SPEC`` under ``limit`` (bytes); the result and its CPU time (s)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([sys.executable, "-m", "groanlab", "validate", str(SPEC)], cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0",
                               **env},
                          capture_output=True, text=True, timeout=1800,
                          preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS,
                                                                (limit, limit)))
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return proc, cpu


def _assert_answer_naming_the_limit(proc: subprocess.CompletedProcess, cpu: float, *,
                                    limit_text: str = "2 GB", most_cpu: float = ANSWER_CPU_S
                                    ) -> None:
    assert cpu < most_cpu, f"{cpu:.1f} s CPU"
    assert proc.returncode in (0, 1, 2), (proc.returncode, proc.stderr[-800:])
    assert "LLVM ERROR" not in proc.stderr and "Traceback" not in proc.stderr
    if proc.returncode == 2:
        errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
        assert len(errors) == 1, proc.stderr
        assert str(SPEC) in errors[0] and "ulimit -v" in errors[0] and limit_text in errors[0]


def test_validate_under_a_2_gb_address_space_answers_without_an_internal_error(tmp_path):
    proc, cpu = _validate_limited(tmp_path)
    _assert_answer_naming_the_limit(proc, cpu)


def test_a_kernel_compile_short_of_address_space_is_refused_not_aborted(tmp_path):
    cold = tmp_path / "kernels"  # an empty kernel cache: numba must compile
    cold.mkdir()
    proc, cpu = _validate_limited(tmp_path, SHORT_LIMIT, NUMBA_CACHE_DIR=str(cold),
                                  GROANLAB_PRECOMPILE="0")
    _assert_answer_naming_the_limit(proc, cpu, limit_text="1.3 GB")
    assert proc.returncode == 2, proc.stderr[-800:]
    assert "compile" in proc.stderr and "kernel cache" in proc.stderr
    assert not any(cold.rglob("*.nbc"))  # nothing compiled, nothing half-written


@pytest.mark.slow
def test_a_cold_kernel_compile_under_2_gb_answers(tmp_path):
    """With an empty kernel cache under 2 GB: the compile fits in what is left (it
    aborted while pyarrow's mimalloc held 1 GiB of the address space)."""
    cold = tmp_path / "kernels"
    cold.mkdir()
    proc, cpu = _validate_limited(tmp_path, NUMBA_CACHE_DIR=str(cold))
    _assert_answer_naming_the_limit(proc, cpu, most_cpu=COMPILE_CPU_S)


def test_the_headroom_check_compares_the_limit_left_with_what_a_compile_takes():
    gb = 10**9
    check_headroom("k", 2 * gb, limit=4 * gb, in_use=2 * gb)  # exactly enough
    with pytest.raises(CompileLimitError) as caught:
        check_headroom("compile groanlab.engine.loop.integrate", gb, limit=2 * gb,
                       in_use=int(1.4 * gb))
    message = str(caught.value)
    assert "compile groanlab.engine.loop.integrate" in message and "0.6 GB" in message
    assert "2 GB (ulimit -v)" in message


def test_without_a_limit_nothing_is_adapted_and_the_use_is_read_from_proc():
    if address_space.address_space_limit() is not None:
        pytest.skip("this test process runs under an address-space limit")
    assert address_space.adapt.__wrapped__() is False
    check_headroom("k", 10**18)  # no limit: nothing to refuse
    in_use = address_space.address_space_in_use()
    assert in_use > 10**7  # an interpreter with numpy maps more than 10 MB
    assert address_space.address_space_in_use(Path("/nonexistent")) == 0


_COMPILE_PEAK = """\
import sys
from numba.core import event
from groanlab._util.address_space import address_space_in_use


def peak():
    return next(int(ln.split()[1]) * 1024 for ln in open("/proc/self/status")
                if ln.startswith("VmPeak:"))


starts = []


class Outermost(event.Listener):
    depth = 0

    def on_start(self, ev):
        if self.depth == 0:
            starts.append(address_space_in_use())
        self.depth += 1

    def on_end(self, ev):
        self.depth -= 1


event.register("numba:compile", Outermost())
from groanlab.cli import main

code = main(["simulate", "caliper-disc-2dof", "--duration", "0.2", "--fs", "1000",
             "--transient", "0", "--json"])
print(code, min(starts), peak(), file=sys.stderr)
"""


@pytest.mark.slow
def test_a_cold_compile_takes_at_most_the_address_space_the_check_asks_for(tmp_path):
    """The figure checked (COMPILE_BYTES) against a cold compile of the engine's kernel
    without a limit, all of it in this process: the peak address space above the use
    before the first compile."""
    cold = tmp_path / "kernels"
    cold.mkdir()
    proc = subprocess.run([sys.executable, "-c", _COMPILE_PEAK], cwd=tmp_path, timeout=1800,
                          env={**os.environ, "PYTHONPATH": str(ROOT),
                               "NUMBA_CACHE_DIR": str(cold), "GROANLAB_PROGRESS": "0",
                               "GROANLAB_PRECOMPILE": "0"},  # the whole compile here
                          capture_output=True, text=True)
    code, before, peak = map(int, proc.stderr.split()[-3:])
    assert code == 0 and any(cold.rglob("*.nbc")), proc.stderr[-800:]
    taken = peak - before
    print(f"cold compile: VmSize {before / 1e9:.3f} GB before, VmPeak {peak / 1e9:.3f} GB: "
          f"{taken / 1e9:.3f} GB taken")
    assert taken <= address_space.COMPILE_BYTES, f"{taken / 1e9:.2f} GB"
    assert taken >= address_space.COMPILE_BYTES / 3, f"{taken / 1e9:.2f} GB"  # not far off
