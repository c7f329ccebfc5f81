"""Damaged files of the measurement-software formats (TDMS, MDF 4, UFF, LVM, WAV, HDF5)
for the bad-input corpus: :func:`add_daq_cases` is called by ``make_corpus.py``.

Good files are written by the formats' own libraries (tests/io/daq_makers.py: npTDMS,
asammdf, pyuff, LVM text, h5py) and groanlab's WAV writer, then cut or overwritten;
the HDF5 cases build hostile link structures with h5py.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parents[2]


def _makers():
    name = "daq_makers"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, TESTS / "io" / "daq_makers.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def _recording():
    from groanlab.recording import Recording, Signal

    t = np.arange(2000) / 1000.0
    return Recording([Signal("Pad accel X", np.sin(2 * np.pi * 37 * t), "m/s^2", fs=1000.0),
                      Signal("Disc accel X", np.cos(2 * np.pi * 37 * t), "m/s^2", fs=1000.0)],
                     {"start_ns": 10**18})


def _hostile_hdf5(out: Path) -> dict[str, tuple[str, str]]:
    import h5py

    with h5py.File(out / "external_link.h5", "w") as fh:
        fh.create_group("channels")["Pad accel X"] = h5py.ExternalLink("/etc/passwd", "/x")
    with h5py.File(out / "soft_link_cycle.h5", "w") as fh:
        group = fh.create_group("channels")
        group["a"] = h5py.SoftLink("/channels/b")
        group["b"] = h5py.SoftLink("/channels/a")
    with h5py.File(out / "huge_claim.h5", "w") as fh:  # 80 GB claimed, nothing written
        dset = fh.create_dataset("channels/Pad accel X", shape=(10**10,), dtype="f8",
                                 chunks=(4096,))
        dset.attrs["unit"], dset.attrs["rate_hz"] = "m/s^2", 1000.0
    with h5py.File(out / "not_layout.h5", "w") as fh:
        fh["x"] = np.arange(10.0)
    return {"external_link.h5": ("error", "HDF5 channel that is an external link"),
            "soft_link_cycle.h5": ("error", "HDF5 soft links in a cycle"),
            "huge_claim.h5": ("error", "HDF5 dataset claiming 1e10 samples"),
            "not_layout.h5": ("error", "HDF5 without the /channels layout")}


def add_daq_cases(out: Path, add: Callable[[str, str, str, bytes | None], None]) -> None:
    """Write the damaged format files into ``out``; ``add(name, expect, what, data)``."""
    import groanlab

    makers = _makers()
    rec = _recording()
    rng = np.random.default_rng(20261218)
    good = {".tdms": makers.make_tdms, ".mf4": makers.make_mdf, ".uff": makers.make_uff,
            ".lvm": makers.make_lvm,
            ".wav": lambda r, p: groanlab.write(r, p), ".h5": makers.make_hdf5}
    data = {}
    for suffix, make in good.items():
        path = make(rec, out / f"good{suffix}")
        data[suffix] = path.read_bytes()
        path.unlink()
    # where a cut leaves something to read, the reader recovers it with a warning
    cuts = {".tdms": ("warn", 0.5), ".mf4": ("error", 0.5), ".uff": ("warn", 0.75),
            ".lvm": ("warn", 0.5), ".wav": ("warn", 0.5), ".h5": ("error", 0.5)}
    for suffix, (expect, share) in cuts.items():
        whole = data[suffix]
        add(f"truncated{suffix}", expect, f"a {suffix[1:].upper()} file cut at "
            f"{share:.0%}", whole[: int(len(whole) * share)])
        head = 16 if suffix != ".wav" else 12
        add(f"garbage{suffix}", "error", f"a {suffix[1:].upper()} signature, then random "
            "bytes", whole[:head] + rng.integers(0, 256, 4000, dtype=np.uint8).tobytes())
    add("header_cut.uff", "error", "a UFF file cut inside its first dataset",
        data[".uff"][: len(data[".uff"]) // 4])
    add("header_cut.lvm", "error", "an LVM file cut inside its header",
        data[".lvm"][:300])
    for name in ("geometry_only.uff", "psd.uff"):
        shutil.copyfile(TESTS / "data" / "uff" / name, out / name)
    add("geometry_only.uff", "error", "UFF geometry datasets, no time history", None)
    add("psd.uff", "error", "UFF 58 PSD, not a time history", None)
    for name, (expect, what) in _hostile_hdf5(out).items():
        add(name, expect, what, None)
