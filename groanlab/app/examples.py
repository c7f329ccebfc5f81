"""The example recordings: synthetic rig recordings from the independent test bench.

The rig recordings (``rig_caliper_disc*``) are made by :mod:`groanlab.testbench`, not by
groanlab's engine: its own equations of motion and ``solve_ivp`` stick/slip integrator,
then its measurement-chain model. They say so in their metadata (``synthetic: true``,
``made_by: groanlab.testbench``):

1. run the test bench's ``caliper-disc-2dof`` with :data:`RIG_PARAMS` (Coulomb
   ``mu_s = 0.6``, ``mu_k = 0.4``) for ``TRANSIENT_S + DURATION_S`` seconds at
   :data:`FS_TRUTH` Hz and drop the transient;
2. pass the pad and disc accelerations through the chain :data:`RIG_CHAIN` (mounting
   resonance 8 kHz, Q 10; causal 8th-order Butterworth anti-alias filter at 4 kHz; a
   sample clock 20 ppm slow; white noise at 38 dB SNR in 10-1000 Hz; 50 Hz hum with its
   3rd harmonic at -35 dB of the pad's RMS; offsets +0.3 / -0.5 m/s², drift 0.02 m/s²
   per s; a 16-bit converter over ±20 m/s²), sampled at :data:`FS` Hz;
3. write the same samples as CSV (the pad accelerometer's output in V at 10.2 mV/g, the
   disc sensor mounted backwards, brake pressure in Pa), as MCAP with one ROS 2
   ``sensor_msgs/msg/Imu`` per sample, and as MCAP in groanlab's batched schema, each
   with a validation spec against the ``caliper-disc-2dof`` preset with the same
   parameters.

``recordings/make_recordings.py`` regenerates the bundled copies; ``groanlab demo`` makes
them afresh when groanlab is installed without its source tree.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np

from groanlab._util.atomic import atomic_open
from groanlab._util.units import STANDARD_GRAVITY
from groanlab.io import write
from groanlab.recording import Recording, Signal
from groanlab.testbench import Chain, generate, measure
from groanlab.testbench.chain import ANALOGUE_OVERSAMPLING

FS = 10_000.0          # Hz, the converter's rate
FS_TRUTH = ANALOGUE_OVERSAMPLING * FS  # Hz, the test bench's output (the analogue stages run here)
TRANSIENT_S = 1.0      # s simulated and dropped
DURATION_S = 3.0       # s kept
SEED = 2019
START_NS = 1_765_000_000_000_000_000  # 2025-12-06T05:46:40Z, the recordings' stated start

#: A groan-like operating point of the student 1-DOF + 1-DOF model: about 20 Hz
#: stick-slip with the caliper ringing near 60 Hz during slip.
RIG_PARAMS = {"k1": 1.0e6, "k2": 2.0e5, "F": 25.0, "v_belt": 0.001}
RIG_FRICTION = {"mu_s": 0.6, "mu_k": 0.4}
PISTON_AREA = 1.0e-3   # m², so the recorded brake pressure is F / A
#: A mild but real measurement chain (hum level set from the pad's RMS: HUM_DB).
RIG_CHAIN = Chain(fs=FS, unit="m/s^2", mount_fn_hz=8000.0, mount_q=10.0, antialias="butter",
                  antialias_order=8, antialias_fraction=0.4, clock_ppm=20.0, snr_db=38.0,
                  mains_hz=50.0, hum_harmonics=(1.0, 0.0, 0.3), drift_m_s2_per_s=0.02,
                  bits=16, full_scale=20.0)
HUM_DB = -35.0
OFFSETS = {"pad_accel": 0.3, "disc_accel": -0.5}   # m/s²
PAD_SENSITIVITY_MV_PER_G = 10.2

def _params_toml(*, with_force: bool) -> str:
    """:data:`RIG_PARAMS` as a TOML inline table (without F when it comes from pressure)."""
    keep = {k: v for k, v in RIG_PARAMS.items() if with_force or k != "F"}
    return "{ " + ", ".join(f"{k} = {v!r}" for k, v in keep.items()) + " }"


def _spec(what: str, name: str, recording: str, channels: str, *, pressure: bool) -> str:
    """A validation spec for one example recording (TOML text)."""
    text = (f"# groanlab example: validate the synthetic rig recording ({what}) against the "
            "preset\n# with the parameters the test bench ran.\n"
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
    run = generate("caliper-disc-2dof", law="coulomb", coefficients=RIG_FRICTION,
                   params=RIG_PARAMS, duration=DURATION_S + 0.01, fs=FS_TRUTH,
                   transient=TRANSIENT_S)
    hum = float(np.std(run.pad_accel)) * 10 ** (HUM_DB / 20)
    n = round(DURATION_S * FS) + 1   # DURATION_S from the first sample to the last
    sensed = {}
    for k, role in enumerate(("pad_accel", "disc_accel")):
        chain = dataclasses.replace(RIG_CHAIN, hum_rms_m_s2=hum, offset_m_s2=OFFSETS[role])
        truth = run.pad_accel if role == "pad_accel" else run.disc_accel
        sensed[role] = measure(truth, FS_TRUTH, chain, seed=SEED + k).values[:n]
    rng = np.random.default_rng(SEED + 2)
    pressure = RIG_PARAMS["F"] / PISTON_AREA * (1 + 0.01 * rng.standard_normal(n))
    meta = {"synthetic": True, "model": "caliper-disc-2dof",
            "params": {**run.params, **RIG_FRICTION}, "made_by": "groanlab.testbench",
            "start_ns": START_NS}
    return Recording([
        Signal("Pad accel X", sensed["pad_accel"], unit="m/s^2", fs=FS,
               meta={"role": "pad_accel"}),
        Signal("Disc accel X", sensed["disc_accel"], unit="m/s^2", fs=FS,
               meta={"role": "disc_accel"}),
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
