"""Rig-like synthetic recordings of caliper-disc-2dof for the validation tests.

The engine simulates the model; :func:`groanlab.validate.sensor.sensor_view` adds sensor
noise, offsets, drift and 16-bit quantisation; the accelerations are then written as a
rig would log them: raw millivolts of accelerometers with 100 mV/g (pad) and 50 mV/g
mounted backwards (disc), plus brake pressure in bar and wheel speed in rad/s, from
which the spec derives the normal force (× piston area) and sliding speed (× friction
radius).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from groanlab._util.units import STANDARD_GRAVITY
from groanlab.io import write
from groanlab.models.presets import preset
from groanlab.recording import Recording, Signal
from groanlab.validate.alongside import simulate_alongside

#: The model of the recordings (normal force and sliding speed come from the conditions).
STRUCTURE = {"m1": 0.5, "m2": 0.5, "k1": 10000.0, "k2": 2000.0, "mu_s": 0.6, "mu_k": 0.4}
PRESSURE_BAR, PISTON_AREA = 1.0, 1e-4          # 1 bar x 1 cm² = 10 N
WHEEL_SPEED, FRICTION_RADIUS = 0.2, 0.1         # 0.2 rad/s x 0.1 m = 0.02 m/s
FS, DURATION, TRANSIENT = 4000.0, 4.0, 2.0


def rig_recording(path: Path, *, seed: int, noise=(0.05, 0.04), offset=(0.4, -0.25),
                  drift=(0.02, -0.01), params=None, raw: bool = True,
                  duration: float = DURATION, fs: float = FS) -> Path:
    """Write a rig-like CSV of caliper-disc-2dof with the given sensor errors.

    ``raw=False`` writes the accelerations in m/s² as ``a_caliper`` and ``a_rotor`` and
    no pressure or wheel-speed channel.
    """
    model = preset("caliper-disc-2dof", F=PRESSURE_BAR * 1e5 * PISTON_AREA,
                   v_belt=WHEEL_SPEED * FRICTION_RADIUS, **{**STRUCTURE, **(params or {})})
    roles = ("pad_accel", "disc_accel")
    view = simulate_alongside(
        model, fs=fs, n=int(duration * fs) + 1, transient_s=TRANSIENT,
        sensor={"noise_rms": dict(zip(roles, noise)), "offset": dict(zip(roles, offset)),
                "drift": dict(zip(roles, drift)), "bits": 16, "full_scale": 100.0,
                "seed": seed})
    if not raw:
        write(Recording([view["pad_accel"].derive(view["pad_accel"].values, "", name="a_caliper"),
                         view["disc_accel"].derive(view["disc_accel"].values, "",
                                                   name="a_rotor")]), path)
        return path
    rng = np.random.default_rng(seed + 1000)
    n = view["pad_accel"].n
    pad_mv = view["pad_accel"].values / STANDARD_GRAVITY * 100.0
    disc_mv = -view["disc_accel"].values / STANDARD_GRAVITY * 50.0
    sigs = [Signal("pad_raw", pad_mv, "mV", fs=fs), Signal("disc_raw", disc_mv, "mV", fs=fs),
            Signal("p_brake", PRESSURE_BAR + rng.normal(0, 0.01, n), "bar", fs=fs),
            Signal("omega_wheel", WHEEL_SPEED + rng.normal(0, 0.002, n), "rad/s", fs=fs)]
    write(Recording(sigs), path)
    return path


def spec_text(recording: str, *, params: dict | None = None, extra: str = "") -> str:
    """A validation spec for the rig recordings, with model parameter overrides."""
    values = {**STRUCTURE, **(params or {})}
    table = ", ".join(f"{k} = {v!r}" for k, v in values.items())
    return f"""\
recording = "{recording}"

[channels.pad_accel]
source = "pad_raw"
sensitivity = 100
sensitivity_unit = "mV/g"

[channels.disc_accel]
source = "disc_raw"
sensitivity = 50
sign = -1

[channels]
brake_pressure = "p_brake"
wheel_speed = "omega_wheel"

[conditions]
piston_area = {PISTON_AREA!r}
friction_radius = {FRICTION_RADIUS!r}

[model]
preset = "caliper-disc-2dof"
params = {{ {table} }}
{extra}"""
