"""The Colas et al. (2019) stick-slip recordings (MATLAB v5, ``t`` and ``Fnorm`` at 2 kHz).

The expected numbers were measured with ``scipy.io.loadmat`` directly (sample count,
first and last time), independently of groanlab; the data are CeCILL-B, see
``shared/datasets/colas2019-stickslip/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io

import groanlab

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / "colas2019-stickslip"

# file: (samples, first t [s], last t [s]) as loaded by scipy.io.loadmat
EXPECTED = {
    "k1002Nm_v1100.mat": (28641, 3.5795, 17.8995),
    "k1002Nm_v42.mat": (751281, 93.9095, 469.5495),
    "k1002Nm_v4300.mat": (7521, 0.9395, 4.6995),
    "k168Nm_v1100.mat": (28721, 3.5895, 17.9495),
    "k168Nm_v42.mat": (751281, 93.9095, 469.5495),
    "k168Nm_v4300.mat": (7521, 0.9395, 4.6995),
    "k2254Nm_v1100.mat": (28641, 3.5795, 17.8995),
    "k2254Nm_v42.mat": (751201, 93.8995, 469.4995),
    "k2254Nm_v4300.mat": (7521, 0.9395, 4.6995),
}

pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason=f"shared data not found at {DATA}")


def test_every_file_is_listed():
    assert sorted(p.name for p in DATA.glob("*.mat")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_colas_file_reads_with_names_counts_rate_duration(name):
    n, t_first, t_last = EXPECTED[name]
    rec = groanlab.read(DATA / name)
    assert rec.meta["format"] == "mat"
    assert rec.names == ["Fnorm"]
    sig = rec["Fnorm"]
    assert sig.n == n
    assert sig.is_uniform and sig.fs == pytest.approx(2000.0, rel=1e-9)
    assert sig.t0 == 0.0
    assert sig.duration == pytest.approx(t_last - t_first, abs=1e-9)
    assert sig.duration == pytest.approx((n - 1) / 2000.0, abs=1e-9)
    assert rec.meta["time_offset_s"] == pytest.approx(t_first, abs=1e-12)
    assert rec.meta["warnings"] == []
    assert sig.role == "friction_force"  # guessed from the name: normalised friction force


def test_colas_values_equal_scipy_sample_for_sample():
    path = DATA / "k168Nm_v4300.mat"
    raw = scipy.io.loadmat(path)
    rec = groanlab.read(path)
    np.testing.assert_array_equal(rec["Fnorm"].values, raw["Fnorm"].ravel())
    np.testing.assert_allclose(rec["Fnorm"].t + rec.meta["time_offset_s"], raw["t"].ravel(),
                               rtol=0, atol=1e-9)


def test_colas_window_in_seconds_from_the_first_sample():
    rec = groanlab.read(DATA / "k168Nm_v4300.mat", t_from=1.0, t_to=2.0)
    sig = rec["Fnorm"]
    assert sig.n == 2001  # 1.0 s .. 2.0 s inclusive at 2 kHz
    assert sig.t0 == pytest.approx(1.0, abs=1e-9)
