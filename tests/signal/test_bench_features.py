"""analyze on recordings of the independent test bench (groanlab.testbench), against its truths.

A subset of ``benchmarks/bench_features.py`` (the whole matrix, docs/analysis.md): stick-slip
recordings (1-DOF, rig, Seemann-Hetzler's multi-slip cycle, Wei's driveline) through the
lab, catman (g, 50 Hz hum) and 16-bit DAQ (60 Hz hum) chains, and
recordings without stick-slip (steady sliding, road vibration, a sweep, impacts, hum only,
noise only) through the same chains.
"""

from __future__ import annotations

import functools
import warnings

import pytest

testbench = pytest.importorskip("groanlab.testbench.matrix")
from groanlab.analysis import analyze  # noqa: E402
from groanlab.testbench.files import recording_of  # noqa: E402
from groanlab.testbench.make import make_case  # noqa: E402

#: Cases are named ``SEED/NAME``: every seed's matrix has the same names.
#: Wei on catman (seed 1717): its 50 Hz hum gated at 35 Hz shows at 120 Hz, a 60 Hz
#: multiple, which is not a hum tone of the other mains (docs/analysis.md, step 1).
HUM_GHOST = ["1717/015_groan_wei-coulomb_catman-g"]
#: Slips of 5.6 samples (287 Hz at 10 kHz, seed 5309): the edges placed on the
#: less-smoothed signal (stick fraction -0.135 on the decided edges, -0.016 placed).
SHORT_SLIPS = ["5309/054_groan_1dof-coulomb_daq-16bit-60hz"]
#: Bursty 1-DOF groan with a Stribeck law: breakaways that ramp up, quiet sliding between
#: the bursts (seed 16, and seed 4242's lab-chain case); seed 4242's catman case groans at
#: 150 Hz, on the third harmonic of its 50 Hz hum.
BURSTY = ["16/025_bursty-groan_1dof-bursty_daq-16bit-60hz",
          "4242/007_bursty-groan_1dof-bursty_lab-24bit",
          "4242/052_bursty-groan_1dof-bursty_catman-g"]

#: Stribeck breakaways whose ramp a detection smoothing at 20 times the stick-slip
#: frequency hides (its rise about the smoothing's), while their half-way point comes
#: half the ramp late: told from jumps on the less-smoothed signal (stick fraction
#: +0.018 to +0.021 at the half-way points).
RAMPS = ["1717/037_groan_1dof-stribeck_lab-24bit", "7321/046_groan_1dof-stribeck_catman-g",
         pytest.param("1717/010_groan_1dof-stribeck_catman-g", marks=pytest.mark.xfail(
             strict=True, reason="stick fraction +0.018, as at the half-way points: its "
                                 "breakaways are not told from jumps"))]

STICK_SLIP = ["16/" + name for name in (
    "009_groan_1dof-coulomb_catman-g", "018_groan_1dof-coulomb_daq-16bit-60hz",
    "021_groan_rig-stribeck_daq-16bit-60hz", "045_groan_1dof-coulomb_catman-g",
    "004_groan_sh-coulomb_lab-24bit", "042_groan_wei-coulomb_lab-24bit",
    # harmonic lines of the stick-slip above 1.7 kHz, no visible resonance
    "020_groan_rig-coulomb_daq-16bit-60hz",
    # a multi-slip cycle: breakaways several times faster than the pattern
    "022_groan_sh-coulomb_daq-16bit-60hz")]
#: Slower to simulate (about 40 s each on the shared machine).
STICK_SLIP_SLOW = ["16/039_groan_rig-stribeck_lab-24bit", "16/003_groan_rig-stribeck_lab-24bit"]
WITHOUT = ["16/" + name for name in (
    "060_sliding_lab-24bit", "067_road_catman-g", "062_sweep_lab-24bit",
    "069_impacts_catman-g", "064_hum_lab-24bit", "073_road_daq-16bit-60hz",
    "065_noise_lab-24bit")]


@functools.cache
def _matrix(seed: int) -> dict:
    return {case.name: case for case in testbench.matrix(seed)}


def _analysed(key: str):
    """Truth and ``analyze`` JSON of the case ``SEED/NAME``."""
    seed, name = key.split("/", 1)
    data = make_case(_matrix(int(seed))[name])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return data.truth, analyze(recording_of(data)).to_dict()


@pytest.mark.parametrize("name", STICK_SLIP + HUM_GHOST + SHORT_SLIPS
                         + [pytest.param(n, marks=pytest.mark.slow) for n in STICK_SLIP_SLOW])
def test_stick_slip_features_match_the_bench(name):
    truth, got = _analysed(name)
    assert truth["groan"] and got["groan"] and got["groan_confidence"] > 0.9
    limit = 0.05 if truth["stick_slip_frequency_hz"] > 150 else 0.03
    assert abs(got["stick_fraction"] - truth["stick_fraction"]) <= limit
    assert got["stick_slip_frequency_hz"] == pytest.approx(truth["stick_slip_frequency_hz"],
                                                           rel=0.01)
    assert abs(got["groan_frequency_hz"] - truth["groan_frequency_hz"]) <= \
        truth["spectrum_resolution_hz"]
    assert got["episodes"] and got["burst_rate_hz"] is None


@pytest.mark.parametrize("name", RAMPS)
def test_stribeck_breakaways_are_the_feet_of_their_ramps(name):
    truth, got = _analysed(name)
    assert got["groan"]
    assert abs(got["stick_fraction"] - truth["stick_fraction"]) <= 0.01
    assert got["stick_slip_frequency_hz"] == pytest.approx(
        truth["stick_slip_frequency_hz"] * truth["clock_frequency_factor"], rel=0.002)


@pytest.mark.parametrize("name", WITHOUT)
def test_no_stick_slip_no_stick_phases(name):
    truth, got = _analysed(name)
    assert not truth["groan"]
    assert got["groan"] is False and got["groan_confidence"] < 0.5
    assert got["stick_fraction"] is None and got["stick_fraction_reason"]
    assert got["episodes"] == [] and got["stick_intervals"] == [] and got["n_stick_phases"] == 0


@pytest.mark.parametrize("name", BURSTY)
def test_bursty_groan_stick_fraction_leaves_the_sliding_between_bursts_out(name):
    truth, got = _analysed(name)
    assert truth["groan"] and got["groan"]
    assert got["burst_rate_hz"] == pytest.approx(truth["burst_rate_hz"], rel=0.02)
    assert truth["stick_fraction"] < 0.15  # the sliding between bursts is most of the record
    limit = 0.05 if truth["stick_slip_frequency_hz"] > 150 else 0.03
    assert abs(got["stick_fraction"] - truth["stick_fraction"]) <= limit
    period = 1.0 / truth["stick_slip_frequency_hz"]
    assert max(b - a for a, b in got["stick_intervals"]) < period
    assert abs(got["groan_frequency_hz"] - truth["groan_frequency_hz"]) <= \
        truth["spectrum_resolution_hz"]


def test_slips_of_a_few_samples_are_found_by_the_wider_look():
    """261 Hz stick-slip at 5 kHz (field IMU): a slip spans about 4 samples, which the
    default smoothing at 0.1 fs flattens (no stick phase found)."""
    truth, got = _analysed("16/029_groan_rig-coulomb_field-imu")
    assert truth["groan"] and got["groan"]
    assert got["stick_slip_frequency_hz"] == pytest.approx(truth["stick_slip_frequency_hz"],
                                                           rel=0.01)
    assert got["settings"]["detection_lowpass_hz"] > 0.15 * truth["fs_hz"]
