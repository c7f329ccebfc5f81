"""Shared fixtures for the viz tests: a small measured and simulated stick-slip pair."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.recording import Recording, Signal

FS = 2000.0
DURATION = 2.0
START_NS = 1_700_000_000_123_456_789


def stick_slip_recording(*, synthetic: bool, n: int = int(FS * DURATION), f0: float = 40.0,
                         extra_names: tuple[str, ...] = ()) -> Recording:
    """A sawtooth-like stick-slip: rel_vel is zero while sticking, a sine arc while slipping."""
    t = np.arange(n) / FS
    phase = (t * f0) % 1.0
    stick = (phase < 0.4).astype(float)
    rel_vel = np.where(stick > 0, 0.0, 0.02 * np.sin(np.pi * (phase - 0.4) / 0.6))
    pad = np.gradient(rel_vel, 1 / FS) + (0.0 if synthetic else 0.05 * np.sin(2 * np.pi * 3 * t))
    disc = 0.3 * np.sin(2 * np.pi * f0 * t + 0.5)
    sigs = [
        Signal("pad_accel" if synthetic else "Pad accel X", pad, "m/s^2", fs=FS,
               meta={"role": "pad_accel"}, history=("read from rig.csv", "scale x9.80665")),
        Signal("disc_accel" if synthetic else "Disc accel", disc, "m/s^2", fs=FS,
               meta={"role": "disc_accel"}),
        Signal("rel_vel", rel_vel, "m/s", fs=FS, meta={"role": "rel_vel"}),
    ]
    if synthetic:
        sigs.append(Signal("stick", stick, "1", fs=FS, meta={"role": "stick"}))
    for i, name in enumerate(extra_names):
        sigs.append(Signal(name, np.full(n // 2, float(i)), "V", fs=FS / 2))
    meta = ({"synthetic": True, "model": "two_mass", "params": {"k1": 2e4, "F_N": 800.0}}
            if synthetic else {"source": "rig.csv", "format": "csv", "start_ns": START_NS,
                               "conditions": {"brake_pressure": 2e5}})
    return Recording(sigs, meta)


def validation_result(*, passed: bool = True) -> dict:
    """A validation dict in the DESIGN.md contract shape."""
    return {
        "verdict": "pass" if passed else "fail",
        "metrics": {
            "stick_slip_frequency_hz": {"value": 40.2, "tolerance": 2.0, "pass": True,
                                        "uncertainty": 0.3, "unit": "Hz",
                                        "description": "stick-slip frequency difference"},
            "r200": {"value": 0.41 if passed else 0.9, "tolerance": 0.5, "pass": passed,
                     "uncertainty": 0.05, "unit": "1",
                     "description": "energy ratio below 200 Hz"},
        },
        "model": {"name": "two_mass", "params": {"k1": 2e4, "F_N": 800.0},
                  "friction": "stribeck"},
        "recording": {"source": "rig.csv"},
        "software": {"groanlab": "0.1.0"},
    }


@pytest.fixture
def measured() -> Recording:
    return stick_slip_recording(synthetic=False)


@pytest.fixture
def simulated() -> Recording:
    return stick_slip_recording(synthetic=True)


@pytest.fixture
def validation() -> dict:
    return validation_result()
