"""Make one case of the matrix: its truth, the chain's output, and the truth's summary."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from groanlab._util.units import STANDARD_GRAVITY
from groanlab.errors import ParameterError
from groanlab.testbench import signals
from groanlab.testbench.chain import Chain, Measured, band_rms, measure
from groanlab.testbench.generator import generate
from groanlab.testbench.matrix import Case
from groanlab.testbench.truth import GROAN_BAND_HZ, spectrum_lines, truth_of


@dataclass(frozen=True)
class CaseData:
    """A made case: measured channels and the truth JSON.

    Attributes
    ----------
    case : Case
        What was made (its chain with the full scale and hum level set).
    channels : dict
        Channel role (``pad_accel``, ``disc_accel``) -> :class:`Measured`.
    truth : dict
        The truth JSON (SI).
    truth_pad_accel : ndarray
        The true pad acceleration (m/s^2) at ``case.fs_truth``, from t = 0 (the record and
        50 ms more).
    """

    case: Case
    channels: dict = field(repr=False)
    truth: dict
    truth_pad_accel: np.ndarray | None = field(default=None, repr=False)


def nice_full_scale(peak: float) -> float:
    """The next value of the 1-2-5 series at or above ``3 * peak`` (a test engineer's range)."""
    need = 3.0 * max(peak, 1e-9)
    decade = 10.0 ** math.floor(math.log10(need))
    return next(m * decade for m in (1.0, 2.0, 5.0, 10.0) if m * decade >= need * (1 - 1e-12))


def _quiet_truth(case: Case, fs: float) -> np.ndarray:
    n = round((case.duration_s + 0.05) * fs)
    rng = np.random.default_rng(case.seed + 1)
    s = case.signal
    if case.kind == "road":
        return signals.road_vibration(n, fs, s["band_hz"], case.level_m_s2, rng)
    if case.kind == "sweep":
        return signals.sine_sweep(n, fs, s["f0_hz"], s["f1_hz"], case.level_m_s2 * np.sqrt(2))
    if case.kind == "impacts":
        span = n / fs
        if s["regular"]:
            times = np.arange(rng.uniform(0, 1 / s["rate_hz"]), span, 1 / s["rate_hz"])
        else:
            times = np.sort(rng.uniform(0, span, rng.poisson(s["rate_hz"] * span)))
        return signals.impacts(n, fs, times, s["ring_hz"], s["damping_ratio"],
                               case.level_m_s2 * 4)
    return np.zeros(n)


def _bench(case: Case, fs: float):
    if case.topology is None or case.law is None:
        raise ParameterError(f"case {case.name}: a simulated case names its topology and law")
    kick = 0.0
    if case.signal.get("start") == "sliding":
        kick = case.signal["kick_fraction"] * case.signal["drive"]
    return generate(case.topology, law=case.law, coefficients=case.coefficients,
                    params=case.params, duration=case.duration_s + 0.05, fs=fs,
                    transient=case.transient_s, burst_rate_hz=case.burst_rate_hz,
                    start=case.signal.get("start", "stick"), kick=kick)


def _final_chain(chain: Chain, truth: np.ndarray, fs: float, hum_db: float | None) -> Chain:
    """Set the hum level (relative to the truth) and the converter range (from its peak)."""
    hum = chain.hum_rms_m_s2
    if hum_db is not None:
        hum = float(np.std(truth)) * 10 ** (hum_db / 20)
    scale = 1.0 / STANDARD_GRAVITY if chain.unit == "g" else 1.0
    peak = (np.max(np.abs(truth)) * 1.6 + abs(chain.offset_m_s2) + hum * 1.5
            + abs(chain.drift_m_s2_per_s) * 5 + 5 * (chain.noise_rms_m_s2 or 0.0)) * scale
    return dataclasses.replace(chain, hum_rms_m_s2=hum, full_scale=nice_full_scale(peak))


def make_case(case: Case) -> CaseData:
    """Run ``case``: generator or signal at the truth's rate, then the chain.

    The record holds ``duration_s`` seconds (the truth is made 50 ms longer so that the
    clock-skewed samples stay inside it).
    """
    fs = case.fs_truth
    run = _bench(case, fs) if case.topology else None
    pad = run.pad_accel if run is not None else _quiet_truth(case, fs)
    roles = {"pad_accel": pad}
    if run is not None and np.any(run.disc_accel):
        roles["disc_accel"] = run.disc_accel
    chain = _final_chain(case.chain, pad, fs, case.hum_db)
    final = dataclasses.replace(case, chain=chain)
    n_keep = round(case.duration_s * chain.fs)
    channels = {}
    for k, (role, values) in enumerate(roles.items()):
        m = measure(values, fs, chain, seed=case.seed + 17 * k)
        channels[role] = dataclasses.replace(m, t=m.t[:n_keep], values=m.values[:n_keep],
                                             clean=m.clean[:n_keep])
    return CaseData(final, channels, _truth_json(final, run, pad, fs, channels["pad_accel"]),
                    truth_pad_accel=pad)


def _truth_json(case: Case, run, pad: np.ndarray, fs: float, measured: Measured) -> dict:
    n = round(case.duration_s * fs)
    band = GROAN_BAND_HZ
    if run is not None:
        # the run is 50 ms longer than the record (for the clock's stretch): truth of the record
        truth = truth_of(run.events, duration=case.duration_s, stuck_at_start=bool(run.stick[0]),
                         pad_accel=pad[:n], fs=fs, band_hz=band).to_dict()
    else:
        lines, width = spectrum_lines(pad[:n], fs, band) if np.any(pad) else \
            ((), 1 / case.duration_s)
        truth = {"groan": False, "stick_fraction": None, "stick_intervals": [],
                 "n_stick_phases": 0, "stick_slip_frequency_hz": None, "episodes": [],
                 "burst_rate_hz": None, "groan_frequency_hz": lines[0] if lines else None,
                 "groan_band_hz": list(band), "spectrum_resolution_hz": width,
                 "pad_accel_rms_m_s2": float(np.std(pad[:n])), "groan_lines_hz": list(lines)}
    clean = measured.clean
    noise_free = band_rms(clean, case.chain.fs, case.chain.snr_band_hz)
    return {
        "name": case.name, "kind": case.kind, **truth,
        "topology": case.topology, "law": case.law,
        "parameters": {**case.params, **case.coefficients},
        "modulation_rate_hz": case.burst_rate_hz,
        "chain": case.chain.to_dict(), "snr_db": case.chain.snr_db,
        "signal_band_rms_m_s2": noise_free,
        "clock_frequency_factor": 1 + case.chain.clock_ppm * 1e-6,
        "fs_hz": case.chain.fs, "fs_truth_hz": fs, "duration_s": case.duration_s,
        "seed": case.seed, "signal": dict(case.signal),
        "made_by": "groanlab.testbench (independent of groanlab.engine)",
    }
