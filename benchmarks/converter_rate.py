"""How the rate a jump-laden acceleration is sampled at before its anti-alias filter moves
the stick detector's slips: test bench against engine, at several oversampling factors.

A friction force jumps at every stick onset and breakaway, so the contact's
acceleration is not band-limited: sampled at a finite rate before the converter's
low-pass, the jumps alias into the band. The test bench samples its truth at
``Case.fs_truth`` (at least ``ANALOGUE_OVERSAMPLING`` times the converter's rate) before
its chain's filter;
``groanlab.validate.alongside.simulate_alongside`` runs the engine at ``OVERSAMPLING``
times the rate. This prints, for one matrix case, the detected stick phases of the
noise-free, hum-free chain applied to the test bench's truth and to the engine at each
factor (through the validation's converter view and through the test bench's chain):

    python benchmarks/converter_rate.py --seed 16 --select 022_ --factors 2,3,4,8
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import warnings

import numpy as np

from groanlab.engine.simulate import simulate, trajectory
from groanlab.models import preset
from groanlab.signal.stickslip import stick_phases
from groanlab.testbench import make
from groanlab.testbench.chain import measure
from groanlab.testbench.matrix import matrix
from groanlab.validate.alongside import converter_samples

#: Simulated time (s) before the compared window, and the window (s).
TRANSIENT_S = 2.0
WINDOW_S = 0.6


def _slips(label: str, pad: np.ndarray, disc: np.ndarray, fs: float) -> None:
    st = stick_phases(pad, disc, fs, baseline_s=0.5)
    iv = st.intervals[1:]
    slips = iv[1:, 0] - iv[:-1, 1]
    print(f"{label:34} {len(iv):4d} stick phases, mean slip {1e3 * np.mean(slips):.3f} ms, "
          f"mean stick {1e3 * np.mean(iv[:-1, 1] - iv[:-1, 0]):.3f} ms")


def _flag_slips(label: str, stick: np.ndarray, fs: float) -> None:
    """Mean slip of a 0/1 stick state (the integrator's own)."""
    edges = np.diff(np.asarray(stick, dtype=int))
    onsets, breakaways = np.flatnonzero(edges == 1) + 1, np.flatnonzero(edges == -1) + 1
    slips = [(onsets[onsets > b][0] - b) / fs for b in breakaways if np.any(onsets > b)]
    print(f"{label:34} {len(slips):4d} slips, mean slip {1e3 * np.mean(slips):.3f} ms")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--select", required=True, help="part of the case name")
    ap.add_argument("--factors", default="2,3,4,8")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    case = next(c for c in matrix(args.seed) if args.select in c.name)
    chain = dataclasses.replace(case.chain, snr_db=None, noise_rms_m_s2=0.0, hum_rms_m_s2=0.0,
                                offset_m_s2=0.0, drift_m_s2_per_s=0.0, bits=None,
                                clock_ppm=0.0)
    fs = chain.fs
    print(f"{case.name}: converter {fs:g} Hz, test bench truth at {case.fs_truth:g} Hz")
    run = make._bench(case, case.fs_truth)
    _slips(f"test bench truth {case.fs_truth / fs:g}x + chain",
           *(measure(x, case.fs_truth, chain).clean for x in (run.pad_accel, run.disc_accel)),
           fs)
    _flag_slips("test bench's own stick state", run.stick > 0.5, case.fs_truth)
    model = preset(case.topology, friction=case.law, **case.params, **case.coefficients)
    x0 = trajectory(model, duration=TRANSIENT_S, fs=1.0 / TRANSIENT_S).y[-1]
    for factor in (int(f) for f in args.factors.split(",")):
        sim = simulate(model, duration=WINDOW_S, fs=factor * fs, x0=x0)
        _flag_slips(f"engine {factor}x, its own stick state",
                    sim.by_role("stick").values > 0.5, factor * fs)
        pad, disc = (sim.by_role(r).values for r in ("pad_accel", "disc_accel"))
        _slips(f"engine {factor}x + converter view",
               *(converter_samples(x, factor * fs, factor) for x in (pad, disc)), fs)
        if factor * fs > 2 * (chain.mount_fn_hz or 0.0):
            _slips(f"engine {factor}x + test bench chain",
                   *(measure(x, factor * fs, chain).clean for x in (pad, disc)), fs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
