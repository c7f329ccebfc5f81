"""Verdicts through a measurement chain: the true model passes, perturbed models fail.

The recordings are the true model's accelerations through two chains: the rig's
(10 kHz, 2 % noise, offsets, slow drift, 16-bit converter) and a catman-style export
(25.6 kHz, in g, 9 kHz mounting resonance, anti-alias filter, 50/150 Hz hum, 25 dB
SNR, see ``chain.py``). Perturbed models: k1 moved so that the stick-slip frequency
moves by more than 15 %, and delta_mu x0.6 and x1.5.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from chain import chain
from validate_rig import STRUCTURE, rig_recording, spec_text

from groanlab.io import write
from groanlab.models.presets import preset
from groanlab.recording import Recording, Signal
from groanlab.validate.alongside import simulate_alongside
from groanlab.validate.compare import validate_model
from groanlab.validate.spec import load_spec, with_overrides

DELTA_MU = STRUCTURE["mu_s"] - STRUCTURE["mu_k"]
FS_EXPORT, DURATION = 25_600.0, 3.0
PERTURBED = {"k1_x0.6": {"k1": 0.6 * STRUCTURE["k1"]},
             "delta_mu_x0.6": {"mu_s": STRUCTURE["mu_k"] + 0.6 * DELTA_MU},
             "delta_mu_x1.5": {"mu_s": STRUCTURE["mu_k"] + 1.5 * DELTA_MU}}


def export_recording(path, *, seed: int, duration: float = DURATION) -> None:
    """The true model through the export chain, written as a CSV in g."""
    model = preset("caliper-disc-2dof", F=10.0, v_belt=0.02, **STRUCTURE)
    true = simulate_alongside(model, fs=FS_EXPORT, n=int(duration * FS_EXPORT) + 1,
                              transient_s=2.0)
    sigs = [Signal(name, chain(true[role].values, FS_EXPORT, seed=seed + i), "g",
                   fs=FS_EXPORT)
            for i, (name, role) in enumerate((("pad_g", "pad_accel"), ("disc_g", "disc_accel")))]
    write(Recording(sigs), path)


EXPORT_SPEC = """\
recording = "export.csv"
[channels.pad_accel]
source = "pad_g"
[channels.disc_accel]
source = "disc_g"
[conditions]
normal_force = 10.0
sliding_speed = 0.02
[model]
preset = "caliper-disc-2dof"
params = {{ {params} }}
"""


@pytest.fixture(scope="module")
def export_spec(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export")
    export_recording(folder / "export.csv", seed=7)
    params = ", ".join(f"{k} = {v!r}" for k, v in STRUCTURE.items())
    (folder / "spec.toml").write_text(EXPORT_SPEC.format(params=params), encoding="utf-8")
    return load_spec(folder / "spec.toml")


def _validate(spec, params=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return validate_model(with_overrides(spec, {"model": {"params": params or {}}})).result


def test_the_export_chain_has_hum_a_resonance_and_is_in_g(export_spec):
    result = _validate(export_spec)
    hum = result["settings"]["conditioning"]["hum_hz"]
    assert any(abs(h - 50) < 0.5 for h in hum) and any(abs(h - 150) < 1.5 for h in hum)
    assert result["settings"]["conditioning"]["band_hz"] == [10.0, 1000.0]


def test_the_true_model_passes_through_the_export_chain(export_spec):
    result = _validate(export_spec)
    assert result["failed"] == [], {n: (m["value"], m["uncertainty"])
                                    for n, m in result["metrics"].items()}
    assert result["verdict"] == "pass", result["undecided"]


@pytest.mark.parametrize("case", list(PERTURBED))
def test_perturbed_models_fail_through_the_export_chain(export_spec, case):
    result = _validate(export_spec, PERTURBED[case])
    assert result["verdict"] == "fail", result["metrics"]


def test_the_true_model_does_not_fail_the_psd_distance_on_a_10_khz_rig(tmp_path):
    clean = simulate_alongside(preset("caliper-disc-2dof", F=10.0, v_belt=0.02, **STRUCTURE),
                               fs=10_000.0, n=30_001, transient_s=2.0)
    rms = [float(np.sqrt(np.mean(clean[r].values ** 2))) for r in ("pad_accel", "disc_accel")]
    rig_recording(tmp_path / "rig.csv", seed=11, fs=10_000.0, duration=3.0,
                  noise=(0.02 * rms[0], 0.02 * rms[1]), offset=(0.4, -0.25),
                  drift=(0.05, -0.03))
    (tmp_path / "spec.toml").write_text(spec_text("rig.csv"), encoding="utf-8")
    result = _validate(load_spec(tmp_path / "spec.toml"))
    psd = result["metrics"]["psd_log_spectral_distance"]
    assert psd["status"] == "pass", psd
    assert result["failed"] == []
