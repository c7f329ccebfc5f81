"""Regenerate the example recordings in this folder.

``python recordings/make_recordings.py`` rewrites the synthetic rig recordings and their
validation specs (made by :func:`groanlab.app.examples.write_examples`: groanlab's engine and
sensor view, see that module for the exact recipe);
``python recordings/make_recordings.py colas`` re-cuts the Colas 2019 excerpts from
``../shared/datasets/colas2019-stickslip/`` (see colas2019/README.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.io

from groanlab.app.examples import write_examples

HERE = Path(__file__).resolve().parent

#: Colas 2019 file -> seconds kept (from 60 s after its first sample), or None for all.
COLAS_EXCERPTS = {"k168Nm_v42": 30.0, "k1002Nm_v42": 30.0, "k2254Nm_v42": 30.0,
                  "k1002Nm_v4300": None}


def make_rig() -> None:
    for path in write_examples(HERE):
        print(f"{path.relative_to(HERE.parent)}  {path.stat().st_size / 1e6:.2f} MB")


def make_colas() -> None:
    src = HERE.parent.parent / "shared" / "datasets" / "colas2019-stickslip"
    for name, seconds in COLAS_EXCERPTS.items():
        data = scipy.io.loadmat(src / f"{name}.mat")
        t, force = data["t"].ravel(), data["Fnorm"].ravel()
        if seconds is None:
            keep, target = np.ones(t.size, bool), HERE / "colas2019" / f"{name}.mat"
        else:
            start = t[0] + 60.0
            keep = (t >= start - 1e-9) & (t < start + seconds - 1e-9)
            target = HERE / "colas2019" / f"{name}_excerpt30s.mat"
        scipy.io.savemat(target, {"t": t[keep].reshape(-1, 1),
                                  "Fnorm": force[keep].reshape(-1, 1)}, do_compression=True)
        print(f"{target.relative_to(HERE.parent)}  {int(keep.sum())} samples")


if __name__ == "__main__":
    for item in sys.argv[1:] or ["rig"]:
        {"rig": make_rig, "colas": make_colas}[item]()
