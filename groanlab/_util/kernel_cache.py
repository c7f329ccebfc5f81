"""Keep numba's on-disk kernel cache honest.

Numba's cache (``cache=True``) checks only the timestamp of the file that holds a jitted
function, not of the files whose functions it inlines or calls: after an edit or an
upgrade of, say, ``engine/dopri.py``, the kernel in ``engine/kernel.py`` would run stale
machine code from the cache. :func:`refresh` keeps one stamp of every kernel source file
and clears the cached kernels when any of them changed. Every module with cached kernels
calls it on import; it runs once per process.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

#: Sub-packages whose modules hold numba kernels with ``cache=True``.
KERNEL_PACKAGES = ("engine", "models", "dynamics", "io")
ROOT = Path(__file__).resolve().parents[1]  # the groanlab package
STAMP = ROOT / "__pycache__" / "numba-kernel-sources.txt"

_refreshed = False


def _kernel_sources() -> list[Path]:
    """Every source file of the kernel packages, sub-packages included."""
    return sorted(p for pkg in KERNEL_PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def sources_digest() -> str:
    """Hash of the name, size and modification time of every kernel source file."""
    digest = hashlib.sha256()
    for path in _kernel_sources():
        st = path.stat()
        digest.update(f"{path.relative_to(ROOT)}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def cache_folders() -> list[Path]:
    """Where numba caches the kernels: ``__pycache__`` next to the sources, and the folders
    under ``NUMBA_CACHE_DIR`` when that is set (numba then caches there instead)."""
    packages = sorted({source.parent for source in _kernel_sources()})
    folders = [package / "__pycache__" for package in packages]
    if os.environ.get("NUMBA_CACHE_DIR"):
        from numba.core import caching, config  # only then: numba is slow to import

        folders += [Path(config.CACHE_DIR) / caching._CacheLocator.get_suitable_cache_subpath(
            str(package / "__init__.py")) for package in packages]
    return folders


def refresh() -> None:
    """Clear the cached kernels if any kernel source changed since they were cached."""
    global _refreshed
    if _refreshed:
        return
    _refreshed = True
    current = sources_digest()
    try:
        if STAMP.read_text(encoding="ascii") == current:
            return
    except OSError:
        pass
    try:
        for folder in cache_folders():
            for cached in folder.glob("*.nb[ic]"):
                cached.unlink(missing_ok=True)
        STAMP.parent.mkdir(exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=STAMP.parent, prefix=".stamp.")
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(current)
        os.chmod(tmp, 0o644)
        os.replace(tmp, STAMP)
    except OSError:  # a read-only install: numba then caches elsewhere or not at all
        pass
