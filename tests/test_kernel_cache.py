"""Stale numba kernels are cleared when any kernel source file changes."""

from __future__ import annotations

import os

from groanlab._util import kernel_cache


def test_refresh_clears_cached_kernels_when_a_source_changes(tmp_path, monkeypatch):
    root = tmp_path / "pkg"
    for pkg in kernel_cache.KERNEL_PACKAGES:
        (root / pkg / "__pycache__").mkdir(parents=True)
        (root / pkg / "mod.py").write_text("x = 1\n")
    cached = root / "engine" / "__pycache__" / "mod.f-1.py311.nbi"
    cached.write_bytes(b"index")
    other = root / "engine" / "__pycache__" / "mod.cpython-311.pyc"
    other.write_bytes(b"bytecode")
    monkeypatch.setattr(kernel_cache, "ROOT", root)
    monkeypatch.setattr(kernel_cache, "STAMP", root / "__pycache__" / "stamp.txt")

    def run():
        monkeypatch.setattr(kernel_cache, "_refreshed", False)
        kernel_cache.refresh()

    run()                                   # no stamp yet: cleared, stamp written
    assert not cached.exists() and other.exists()
    cached.write_bytes(b"index")
    run()                                   # nothing changed: the cache stays
    assert cached.exists()
    src = root / "models" / "mod.py"
    src.write_text("x = 22\n")              # another file than the cached function's
    os.utime(src, ns=(1, 1))
    run()
    assert not cached.exists()


def test_refresh_also_clears_a_numba_cache_dir(tmp_path, monkeypatch):
    from numba.core import caching, config

    root = tmp_path / "pkg"
    for pkg in kernel_cache.KERNEL_PACKAGES:
        (root / pkg / "__pycache__").mkdir(parents=True)
        (root / pkg / "mod.py").write_text("x = 1\n")
    user_dir = tmp_path / "numba-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(user_dir))
    monkeypatch.setattr(config, "CACHE_DIR", str(user_dir))
    monkeypatch.setattr(kernel_cache, "ROOT", root)
    monkeypatch.setattr(kernel_cache, "STAMP", root / "__pycache__" / "stamp.txt")
    # where numba itself would put the cache of engine/mod.py under NUMBA_CACHE_DIR
    locator = caching.UserProvidedCacheLocator(lambda: None, str(root / "engine" / "mod.py"))
    cached = os.path.join(locator.get_cache_path(), "mod.f-1.py311.nbi")
    os.makedirs(os.path.dirname(cached), exist_ok=True)
    with open(cached, "wb") as fh:
        fh.write(b"index")
    monkeypatch.setattr(kernel_cache, "_refreshed", False)
    kernel_cache.refresh()
    assert not os.path.exists(cached)
