"""numba's kernel cache is keyed on every kernel source, and importing groanlab deletes nothing."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import groanlab
from groanlab._util import kernel_cache

PKG = Path(groanlab.__file__).parent


def _tree(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def test_the_digest_follows_the_content_of_kernel_sources_only(tmp_path):
    root = tmp_path / "pkg"
    _tree(root, {
        "__init__.py": "",
        "engine/__init__.py": "",
        "engine/kern.py": """
            import numba
            from pkg.engine.consts import K
            @numba.njit(cache=True)
            def f(x):
                return x + K
            """,
        "engine/consts.py": "K = 1.0\n",
        "io/reader.py": "def read(path):\n    return path\n",
    })
    assert [p.relative_to(root).as_posix() for p in kernel_cache.kernel_sources(root)] == [
        "engine/consts.py", "engine/kern.py"]
    first = kernel_cache.digest_of(root)
    os.utime(root / "engine" / "kern.py", ns=(1, 1))       # a checkout: times only
    (root / "io" / "reader.py").write_text("def read(path):\n    return str(path)\n")
    assert kernel_cache.digest_of(root) == first
    (root / "engine" / "consts.py").write_text("K = 2.0\n")  # a constant frozen in f
    assert kernel_cache.digest_of(root) != first


_RUN = """
import sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from groanlab._util import kernel_cache
kernel_cache.ROOT = Path(sys.argv[1]) / "keyed"
kernel_cache.install()
import keyed.kern, plain.kern
print(keyed.kern.f(1.0), plain.kern.f(1.0))
"""


def test_an_edited_constant_recompiles_the_kernel_that_froze_it(tmp_path):
    kernel = """
        import numba
        from {pkg}.consts import K
        @numba.njit(cache=True)
        def f(x):
            return x + K
        """
    for pkg in ("keyed", "plain"):  # plain: outside the keyed root, numba's own stamp
        _tree(tmp_path, {f"{pkg}/__init__.py": "", f"{pkg}/kern.py": kernel.format(pkg=pkg),
                         f"{pkg}/consts.py": "K = 1.0\n"})
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(PKG.parent)

    def run() -> list[float]:
        out = subprocess.run([sys.executable, "-c", _RUN, str(tmp_path)], env=env,
                             capture_output=True, text=True, check=True).stdout
        return [float(x) for x in out.split()]

    assert run() == [2.0, 2.0]
    assert list((tmp_path / "keyed" / "__pycache__").glob("kern.f-*.nbi"))
    for pkg in ("keyed", "plain"):
        (tmp_path / pkg / "consts.py").write_text("K = 2.0\n")
    # numba alone reuses the kernel compiled with K = 1 (kern.py did not change)
    assert run() == [3.0, 2.0]


_CACHED_KERNEL = re.compile(r"(?m)^(@numba\.njit|\w+ = numba\.njit)\([^\n]*cache=True")


def test_every_module_with_cached_kernels_installs_the_keyed_cache_first():
    bad = []
    for path in sorted(PKG.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        kernel = _CACHED_KERNEL.search(text)
        if kernel is None:
            continue
        if not 0 <= text.find("\nkernel_cache.install()") < kernel.start():
            bad.append(str(path.relative_to(PKG.parent)))
    assert not bad, f"call kernel_cache.install() before the first kernel in: {bad}"


def test_importing_groanlab_imports_no_kernel_module():
    out = subprocess.run(
        [sys.executable, "-c", "import sys, groanlab; "
         "print(sorted(m for m in sys.modules if m == 'numba' or 'kernel_cache' in m))"],
        env={**os.environ, "PYTHONPATH": str(PKG.parent)}, capture_output=True, text=True,
        check=True).stdout
    assert out.strip() == "[]"
