"""The example recordings: groanlab's synthetic rig recordings and their validation specs.

The synthetic rig recordings (``rig_caliper_disc*``) are made by groanlab's own engine
and sensor view, and say so in their metadata (``synthetic: true``):

1. simulate ``caliper-disc-2dof`` with :data:`RIG_PARAMS` for ``TRANSIENT_S +
   DURATION_S`` seconds at :data:`FS` Hz and drop the transient;
2. pass the pad and disc accelerations through :func:`groanlab.validate.sensor.sensor_view`
   with the sensor errors in :data:`SENSOR` (white noise of 5 % of the relative
   acceleration RMS, offsets, drift, a 16-bit converter over ±20 m/s²);
3. write the same samples as CSV (the pad accelerometer's output in V at 10.2 mV/g, the
   disc sensor mounted backwards, brake pressure in Pa), as MCAP with one ROS 2
   ``sensor_msgs/msg/Imu`` per sample, and as MCAP in groanlab's batched schema, each
   with a validation spec.

``recordings/make_recordings.py`` regenerates the bundled copies; ``groanlab demo`` makes
them afresh when groanlab is installed without its source tree.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from groanlab.atomic import atomic_open
from groanlab.engine.simulate import simulate
from groanlab.io import write
from groanlab.models.presets import preset
from groanlab.recording import Recording, Signal
from groanlab.units import STANDARD_GRAVITY
from groanlab.validate.sensor import sensor_view

FS = 10_000.0          # Hz
TRANSIENT_S = 1.0      # s simulated and dropped
DURATION_S = 3.0       # s kept
SEED = 2019
START_NS = 1_765_000_000_000_000_000  # 2025-12-06T05:46:40Z, the recordings' stated start

#: A groan-like operating point of the student 1-DOF + 1-DOF model: about 20 Hz
#: stick-slip with the caliper ringing near 60 Hz during slip.
RIG_PARAMS = {"k1": 1.0e6, "k2": 2.0e5, "F": 25.0, "v_belt": 0.001}
PISTON_AREA = 1.0e-3   # m², so the recorded brake pressure is F / A
SENSOR = {"noise_fraction": 0.05, "offset": {"pad_accel": 0.3, "disc_accel": -0.5},
          "drift": 0.02, "bits": 16, "full_scale": 20.0}
PAD_SENSITIVITY_MV_PER_G = 10.2

def _params_toml(*, with_force: bool) -> str:
    """:data:`RIG_PARAMS` as a TOML inline table (without F when it comes from pressure)."""
    keep = {k: v for k, v in RIG_PARAMS.items() if with_force or k != "F"}
    return "{ " + ", ".join(f"{k} = {v!r}" for k, v in keep.items()) + " }"


def _spec(what: str, name: str, recording: str, channels: str, *, pressure: bool) -> str:
    """A validation spec for one example recording (TOML text)."""
    text = (f"# groanlab example: validate the synthetic rig recording ({what}) against the "
            "model that made it.\n"
            f"# Run: groanlab validate recordings/{name}\n"
            f'recording = "{recording}"\n\n{channels}\n'
            f'[model]\npreset = "caliper-disc-2dof"\n'
            f"params = {_params_toml(with_force=not pressure)}\n")
    if pressure:
        text += (f"\n[conditions]\npiston_area = {PISTON_AREA!r}"
                 "       # m²: normal force = mean brake pressure x piston area\n")
    return text


#: Validation spec file -> its TOML text (each names its recording). The one list of examples.
SPECS: dict[str, str] = {
    "rig_caliper_disc_csv.toml": _spec("CSV", "rig_caliper_disc_csv.toml",
                                       "rig_caliper_disc.csv", f"""\
[channels.pad_accel]
source = "Pad accel X"
sensitivity = {PAD_SENSITIVITY_MV_PER_G}        # the CSV holds the accelerometer's output in V
sensitivity_unit = "mV/g"

[channels.disc_accel]
source = "Disc accel X"
sign = -1                 # this sensor was mounted against the direction of travel

[channels]
brake_pressure = "Brake pressure"
""", pressure=True),
    "rig_caliper_disc_imu.toml": _spec(
        "MCAP, one ROS 2 sensor_msgs/msg/Imu per sample", "rig_caliper_disc_imu.toml",
        "rig_caliper_disc_imu.mcap", """\
[channels]
pad_accel = "/pad/imu:linear_acceleration.x"
disc_accel = "/disc/imu:linear_acceleration.x"
""", pressure=False),
    "rig_caliper_disc_batched.toml": _spec(
        "MCAP, groanlab's batched schema", "rig_caliper_disc_batched.toml",
        "rig_caliper_disc_batched.mcap", """\
[channels]
pad_accel = "/groanlab/batch:Pad accel X"
disc_accel = "/groanlab/batch:Disc accel X"
brake_pressure = "/groanlab/batch:Brake pressure"
""", pressure=True),
}


def rig_recording() -> Recording:
    """The synthetic rig recording in SI: pad and disc acceleration, brake pressure."""
    model = preset("caliper-disc-2dof", **RIG_PARAMS)
    sim = simulate(model, duration=TRANSIENT_S + DURATION_S, fs=FS).window(TRANSIENT_S, None)
    rel_rms = float(np.std(sim.by_role("pad_accel").values - sim.by_role("disc_accel").values))
    errors = {k: v for k, v in SENSOR.items() if k != "noise_fraction"}
    sensed = sensor_view(sim, seed=SEED, noise_rms=SENSOR["noise_fraction"] * rel_rms, **errors)
    pad, disc = sensed.by_role("pad_accel"), sensed.by_role("disc_accel")
    rng = np.random.default_rng(SEED + 1)
    pressure = RIG_PARAMS["F"] / PISTON_AREA * (1 + 0.01 * rng.standard_normal(pad.n))
    meta = {"synthetic": True, "model": "caliper-disc-2dof", "params": dict(model.params),
            "made_by": "groanlab.examples", "start_ns": START_NS}
    return Recording([
        Signal("Pad accel X", pad.values, unit="m/s^2", fs=FS, meta={"role": "pad_accel"}),
        Signal("Disc accel X", disc.values, unit="m/s^2", fs=FS, meta={"role": "disc_accel"}),
        Signal("Brake pressure", pressure, unit="Pa", fs=FS, meta={"role": "brake_pressure"}),
    ], meta)


def raw_csv_flavour(rec: Recording) -> Recording:
    """The CSV flavour: the pad accelerometer's output in V, the disc sensor sign-flipped."""
    pad, disc = rec["Pad accel X"], rec["Disc accel X"]
    volts = pad.values / STANDARD_GRAVITY * PAD_SENSITIVITY_MV_PER_G * 1e-3
    return rec.replace([
        Signal("Pad accel X", volts, unit="V", fs=FS, meta={"role": "pad_accel"}),
        Signal("Disc accel X", -disc.values, unit="m/s^2", fs=FS, meta={"role": "disc_accel"}),
        rec["Brake pressure"],
    ])


def write_examples(folder: str | Path) -> list[Path]:
    """Write the synthetic rig recordings and their specs into ``folder``.

    Returns
    -------
    list of Path
        The files written (recordings, then specs).
    """
    folder = Path(folder)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an example must not clip or lose anything
        rec = rig_recording()
    written = [
        write(raw_csv_flavour(rec), folder / "rig_caliper_disc.csv"),
        write(rec.select(["Pad accel X", "Disc accel X"]), folder / "rig_caliper_disc_imu.mcap",
              schema="imu"),
        write(rec, folder / "rig_caliper_disc_batched.mcap", schema="batched"),
    ]
    for name, text in SPECS.items():
        with atomic_open(folder / name, "w", encoding="utf-8") as fh:
            fh.write(text)
        written.append(folder / name)
    return written
