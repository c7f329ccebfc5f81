"""Key numba's on-disk kernel cache on every kernel source, not only the kernel's own file.

Numba's cache (``cache=True``) stores, next to each compiled function, a stamp of the
file that defines it and reuses the machine code while that stamp matches. A kernel also
inlines functions and freezes constants from other files: after an edit of, say,
``engine/dopri.py`` or ``models/friction.py``, the kernel of ``engine/loop.py`` would run
stale machine code. :func:`install` puts locators in front of numba's own for the
functions defined inside groanlab: the same cache folders (``__pycache__`` next to the
source, or ``NUMBA_CACHE_DIR``), but the stamp numba stores and compares when it loads a
kernel also holds :func:`sources_digest`, a hash of the content of every kernel source.
So an edited kernel source makes numba compile afresh where the kernel is compiled, and
nothing is ever deleted; edits of other modules (readers, CLI, docs), a checkout that only
touches modification times and importing groanlab leave the cache alone.

Every module that defines ``cache=True`` kernels calls :func:`install` before them.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from pathlib import Path
from typing import Any

#: The groanlab package: only functions defined under it get the digest in their stamp.
ROOT = Path(__file__).resolve().parents[1]


def _imports_numba(tree: ast.Module) -> bool:
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "numba"
                                                for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "numba":
            return True
    return False


def _module_file(root: Path, module: str) -> Path | None:
    """File of groanlab module ``module`` under ``root`` (the package folder), if any."""
    parts = module.split(".")[1:]
    for candidate in (root.joinpath(*parts).with_suffix(".py"),
                      root.joinpath(*parts, "__init__.py")):
        if parts and candidate.is_file():
            return candidate
    return None


def _groanlab_imports(tree: ast.Module, root: Path) -> set[Path]:
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        found |= {path for name in names if name.split(".")[0] == root.name
                  and (path := _module_file(root, name)) is not None}
    return found


def kernel_sources(root: Path = ROOT) -> list[Path]:
    """The files a kernel's machine code depends on.

    Parameters
    ----------
    root : Path
        The package folder.

    Returns
    -------
    list of Path
        Every module under ``root`` that imports numba, and every module of the package
        those import directly (constants and helpers frozen into the kernels), sorted.
    """
    sources: set[Path] = set()
    for path in root.rglob("*.py"):
        tree = ast.parse(path.read_bytes())
        if _imports_numba(tree):
            sources |= {path} | _groanlab_imports(tree, root)
    return sorted(sources)


def digest_of(root: Path) -> str:
    """SHA-256 over the relative names and contents of :func:`kernel_sources` of ``root``."""
    digest = hashlib.sha256()
    for path in kernel_sources(root):
        digest.update(f"{path.relative_to(root)}\n".encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


@functools.cache
def sources_digest() -> str:
    """:func:`digest_of` the installed package, computed once per process."""
    return digest_of(ROOT)


def _keyed_on_sources(base: Any) -> type:
    """A subclass of numba locator ``base`` for groanlab's functions, digest in the stamp."""

    class Keyed(base):
        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if not Path(py_file).resolve().is_relative_to(ROOT):
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self) -> Any:
            return (super().get_source_stamp(), sources_digest())

    Keyed.__name__ = Keyed.__qualname__ = f"Groanlab{base.__name__}"
    return Keyed


@functools.cache
def install() -> None:
    """Key the cache of groanlab's kernels on :func:`sources_digest` (once per process).

    Call before any ``@numba.njit(cache=True)`` runs: numba takes the stamp when the
    decorator enables caching, and compares it when it loads a kernel.
    """
    from numba.core import caching  # a kernel module imports numba anyway

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # type: ignore[attr-defined]
    classes = impl._locator_classes
    impl._locator_classes = [_keyed_on_sources(c) for c in classes] + list(classes)
