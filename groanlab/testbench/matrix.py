"""The test matrix: stick-slip recordings and recordings without stick-slip, with truths.

:func:`matrix` describes the cases (deterministic from a seed, cheap: nothing is
simulated); :func:`make_case` runs one (generator or signal, then the chain) and
:func:`groanlab.testbench.files.write_case` writes it with its truth JSON.

Stick-slip cases start from a **design** per topology and law (:data:`DESIGNS`:
parameters and the approximate stick-slip frequency and pad RMS they give) and scale it
with :func:`~groanlab.testbench.topologies.scaled_params` to a target groan frequency
(15-300 Hz, log-uniform) and level; the truth is what the run gives, not the target.
Bursty designs set every damper so that steady sliding is marginally stable at the mean
normal force (:func:`~groanlab.testbench.sliding.marginal_damping_scale`), so the
modulated force swings the system in and out of stick-slip.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groanlab.testbench.chain import ANALOGUE_OVERSAMPLING, Chain
from groanlab.testbench.laws import switch_law
from groanlab.testbench.sliding import marginal_damping_scale
from groanlab.testbench.topologies import TOPOLOGIES, scaled_params, topology


@dataclass(frozen=True)
class Design:
    """A parameter set that gives stick-slip, before scaling.

    Attributes
    ----------
    topology, law : str
        Topology and friction law.
    params, coefficients : mapping
        Structural parameters and law coefficients (SI).
    approx_hz : float
        Stick-slip frequency it gives, approximately (Hz; ``tests/testbench`` checks 10 %).
    approx_rms : float
        Pad-acceleration RMS it gives, approximately (m/s^2).
    burst_ratio : float or None
        Bursty designs: stick-slip frequency over modulation rate.
    """

    topology: str
    law: str
    params: Mapping[str, float]
    coefficients: Mapping[str, float]
    approx_hz: float
    approx_rms: float
    burst_ratio: float | None = None


_COULOMB = {"mu_s": 0.6, "mu_k": 0.4}
_RIG = {"k1": 1e6, "k2": 2e5, "F": 25.0}

#: Design name -> :class:`Design`.
DESIGNS: dict[str, Design] = {
    "1dof-coulomb": Design("minimal-1dof", "coulomb", {}, _COULOMB, 2.11, 0.123),
    "1dof-stribeck": Design("minimal-1dof", "stribeck", {},
                            {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 1000.0}, 2.04, 0.13),
    "rig-coulomb": Design("caliper-disc-2dof", "coulomb", _RIG, _COULOMB, 20.25, 0.894),
    "rig-stribeck": Design("caliper-disc-2dof", "stribeck", _RIG,
                           {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 1000.0}, 19.95, 0.9),
    "sh-coulomb": Design("seemann-hetzler-2dof", "coulomb", {}, _COULOMB, 29.9, 254.0),
    "sh-stribeck": Design("seemann-hetzler-2dof", "stribeck", {},
                          {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 20.0}, 29.5, 256.0),
    "wei-coulomb": Design("wei-4dof", "coulomb", {}, {"mu_s": 0.6, "mu_k": 0.39}, 240.0, 32.1),
    "1dof-bursty": Design("minimal-1dof", "stribeck", {"F": 1.65},
                          {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 2000.0}, 6.6, 0.05, 26.0),
    "rig-bursty": Design("caliper-disc-2dof", "stribeck", {**_RIG, "v_belt": 1e-3},
                         {"mu_H": 0.6, "mu_G": 0.4, "c_mu": 1000.0}, 32.0, 2.0, 16.0),
}

#: Chain name -> template (SNR, full scale and hum level are set per case).
CHAINS: dict[str, Chain] = {
    "lab-24bit": Chain(fs=25600.0, unit="m/s^2", mount_fn_hz=20000.0, mount_q=15.0,
                       antialias="butter", bits=24, mains_hz=50.0),
    "catman-g": Chain(fs=25600.0, unit="g", mount_fn_hz=9000.0, mount_q=10.0,
                      antialias="ellip", mains_hz=50.0, hum_harmonics=(1.0, 0.0, 0.4),
                      clock_ppm=200.0, bits=24, time_decimals=6),
    "daq-16bit-60hz": Chain(fs=10000.0, unit="m/s^2", mount_fn_hz=12000.0, mount_q=20.0,
                            antialias="butter", mains_hz=60.0, hum_harmonics=(1.0, 0.2, 0.5),
                            clock_ppm=-50.0, bits=16, offset_m_s2=0.3,
                            drift_m_s2_per_s=0.01, time_decimals=4),
    "field-imu": Chain(fs=5000.0, unit="m/s^2", mount_fn_hz=2400.0, mount_q=5.0,
                       antialias="ellip", pink_fraction=0.5, mains_hz=50.0, clock_ppm=500.0,
                       bits=16, offset_m_s2=-0.5, drift_m_s2_per_s=0.05),
}
#: Chain -> file format its recordings are written in.
CHAIN_FORMAT = {"lab-24bit": "csv", "catman-g": "catman", "daq-16bit-60hz": "csv",
                "field-imu": "mcap"}

GROAN_KINDS = ("groan", "bursty-groan")
QUIET_KINDS = ("sliding", "road", "sweep", "impacts", "hum", "noise")


@dataclass(frozen=True)
class Case:
    """One recording of the matrix (everything needed to make it again).

    Attributes
    ----------
    name : str
        File stem.
    kind : str
        ``groan``, ``bursty-groan``, ``sliding``, ``road``, ``sweep``, ``impacts``,
        ``hum`` or ``noise``.
    chain_name : str
        Key of :data:`CHAINS`.
    chain : Chain
        Chain settings (full scale and hum level set when the case is made).
    file_format : str
        ``csv`` (groanlab CSV), ``catman`` (catman-style ASCII, g) or ``mcap``.
    duration_s, transient_s : float
        Record length and simulated transient dropped (s).
    seed : int
        Seed of the case's random draws (signal and chain).
    design : str or None
        Key of :data:`DESIGNS` for simulated cases.
    topology, law : str or None
        Simulated cases: topology and law.
    params, coefficients : dict
        Simulated cases: scaled structural parameters and law coefficients (SI).
    burst_rate_hz : float or None
        Normal-force modulation rate (Hz) of bursty cases.
    target_hz : float or None
        Design target of the stick-slip frequency (Hz); the truth is measured.
    level_m_s2 : float
        Target RMS of the truth acceleration (m/s^2); 0 for hum and noise only.
    hum_db : float or None
        Hum RMS relative to the truth's RMS (dB) for signal cases; None: absolute in the chain.
    signal : dict
        Non-simulated cases: what the truth signal is (band, sweep, impact settings).
    """

    name: str
    kind: str
    chain_name: str
    chain: Chain
    file_format: str
    duration_s: float
    transient_s: float
    seed: int
    design: str | None = None
    topology: str | None = None
    law: str | None = None
    params: dict = field(default_factory=dict)
    coefficients: dict = field(default_factory=dict)
    burst_rate_hz: float | None = None
    target_hz: float | None = None
    level_m_s2: float = 0.0
    hum_db: float | None = None
    signal: dict = field(default_factory=dict)

    @property
    def fs_truth(self) -> float:
        """Rate of the truth (Hz): an integer multiple of the chain's, at least
        ``ANALOGUE_OVERSAMPLING`` times, above 2.5x the mounting resonance."""
        need = max(ANALOGUE_OVERSAMPLING * self.chain.fs, 2.5 * (self.chain.mount_fn_hz or 0.0))
        return self.chain.fs * int(np.ceil(need / self.chain.fs))

    def to_dict(self) -> dict:
        """JSON-ready description (SI)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["chain"] = self.chain.to_dict()
        out["fs_truth_hz"] = self.fs_truth
        return out


def _scaled(design: Design, target_hz: float, level: float) -> tuple[dict, dict]:
    """Scaled parameters and coefficients of ``design`` for ``target_hz`` and RMS ``level``."""
    base = {**TOPOLOGIES[design.topology][1], **design.params}
    coefficients = dict(design.coefficients)
    if design.burst_ratio is not None:
        topo = topology(design.topology, base)
        law = switch_law(design.law, coefficients)
        s = marginal_damping_scale(topo, law)
        kinds = TOPOLOGIES[design.topology][2]
        base = {k: v * s if kinds.get(k) == "c" else v for k, v in base.items()}
    time = target_hz / design.approx_hz
    length = level / (design.approx_rms * time ** 2)
    if "c_mu" in coefficients:
        coefficients["c_mu"] /= time * length
    return scaled_params(design.topology, base, time=time, length=length), coefficients


def _log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(np.exp(rng.uniform(np.log(low), np.log(high))))


def _groan_case(i: int, design_name: str, chain_name: str, rng: np.random.Generator) -> Case:
    design = DESIGNS[design_name]
    ratio = design.burst_ratio
    bursty = ratio is not None
    target = _log_uniform(rng, 40.0 if bursty else 15.0, 300.0)
    level = _log_uniform(rng, 2.0, 150.0)
    params, coefficients = _scaled(design, target, level)
    burst = target / ratio if ratio is not None else None
    # about 60 cycles (continuous) or 4.5 bursts: enough for the features, files stay small
    duration = float(np.clip(4.5 / burst, 1.0, 3.0)) if burst is not None else \
        float(np.clip(60.0 / target, 0.5, 2.0))
    chain = dataclasses.replace(CHAINS[chain_name], snr_db=round(float(rng.uniform(15, 40)), 1))
    kind = "bursty-groan" if bursty else "groan"
    return Case(name=f"{i:03d}_{kind}_{design_name}_{chain_name}", kind=kind,
                chain_name=chain_name, chain=chain, file_format=CHAIN_FORMAT[chain_name],
                duration_s=duration, transient_s=max(0.2, 15.0 / target),
                seed=int(rng.integers(2 ** 31)), design=design_name,
                topology=design.topology, law=design.law, params=params,
                coefficients=coefficients, burst_rate_hz=burst, target_hz=target,
                level_m_s2=level, hum_db=round(float(rng.uniform(-40, -15)), 1))


def _quiet_case(i: int, kind: str, chain_name: str, rng: np.random.Generator) -> Case:
    base = CHAINS[chain_name]
    seed = int(rng.integers(2 ** 31))
    common: dict[str, Any] = dict(
        name=f"{i:03d}_{kind}_{chain_name}", kind=kind, chain_name=chain_name,
        file_format=CHAIN_FORMAT[chain_name], duration_s=1.0 if kind == "sliding" else 2.0,
        transient_s=0.0, seed=seed)
    snr = dataclasses.replace(base, snr_db=round(float(rng.uniform(15, 40)), 1))
    level = _log_uniform(rng, 0.5, 50.0)
    if kind == "sliding":
        design_name = ("1dof-coulomb", "rig-coulomb", "sh-coulomb")[i % 3]
        design = DESIGNS[design_name]
        target = _log_uniform(rng, 15.0, 300.0)
        params, coefficients = _scaled(design, target, level)
        kinds = TOPOLOGIES[design.topology][2]
        params = {k: v * 20.0 if kinds.get(k) == "c" else v for k, v in params.items()}
        drive = next(v for k, v in params.items() if kinds.get(k) == "v")
        return Case(**common, chain=snr, design=design_name, topology=design.topology,
                    law=design.law, params=params, coefficients=coefficients,
                    level_m_s2=level, hum_db=-30.0,
                    signal={"start": "sliding", "kick_fraction": -0.3, "drive": drive})
    if kind == "road":
        low, high = rng.uniform(2, 10), _log_uniform(rng, 30.0, 300.0)
        return Case(**common, chain=snr, level_m_s2=level, hum_db=-30.0,
                    signal={"band_hz": [float(low), high]})
    if kind == "sweep":
        return Case(**common, chain=snr, level_m_s2=level, hum_db=-30.0,
                    signal={"f0_hz": float(rng.uniform(10, 30)),
                            "f1_hz": _log_uniform(rng, 300.0, 1000.0)})
    if kind == "impacts":
        regular = bool(i % 2)
        rate = float(rng.uniform(1.0, 6.0))
        return Case(**common, chain=snr, level_m_s2=level, hum_db=-30.0,
                    signal={"rate_hz": rate, "regular": regular,
                            "ring_hz": _log_uniform(rng, 40.0, 600.0),
                            "damping_ratio": float(rng.uniform(0.01, 0.05))})
    if kind == "hum":
        chain = dataclasses.replace(base, hum_rms_m_s2=_log_uniform(rng, 0.02, 0.5),
                                    noise_rms_m_s2=_log_uniform(rng, 1e-3, 1e-2))
        return Case(**common, chain=chain)
    chain = dataclasses.replace(base, noise_rms_m_s2=_log_uniform(rng, 0.01, 0.5),
                                pink_fraction=float(rng.uniform(0, 1)))
    return Case(**common, chain=chain)


def matrix(seed: int = 16, *, n_groan: int = 60, n_quiet: int = 120) -> list[Case]:
    """The cases of the test matrix (descriptions only; deterministic from ``seed``).

    Stick-slip cases cycle through :data:`DESIGNS` (continuous and bursty) and
    :data:`CHAINS`; the others through the kinds ``sliding, road, sweep, impacts, hum,
    noise`` and the chains.

    Parameters
    ----------
    seed : int
        Seed of every random draw (targets, levels, SNR, signals, noise).
    n_groan, n_quiet : int
        Numbers of cases with and without stick-slip.
    """
    rng = np.random.default_rng(seed)
    designs, chains = list(DESIGNS), list(CHAINS)
    cases = []
    for i in range(n_groan):
        cases.append(_groan_case(i, designs[i % len(designs)],
                                 chains[(i // len(designs)) % len(chains)], rng))
    for j in range(n_quiet):
        cases.append(_quiet_case(n_groan + j, QUIET_KINDS[j % len(QUIET_KINDS)],
                                 chains[(j // len(QUIET_KINDS)) % len(chains)], rng))
    return cases
