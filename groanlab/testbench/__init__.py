"""groanlab's independent test bench: reference recordings with a known truth.

Nothing here is built on :mod:`groanlab.engine` or :mod:`groanlab.models`: the equations
of motion (:mod:`~groanlab.testbench.topologies`), the friction laws
(:mod:`~groanlab.testbench.laws`) and the switched integrator
(:mod:`~groanlab.testbench.switching`, ``scipy.integrate.solve_ivp`` with stick/slip
events) are written separately from the papers, so recordings made here test groanlab
without sharing its assumptions. The truth (:class:`Truth`) comes from the integrator's
own stick flags.

- :func:`generate` — one run of a topology (``minimal-1dof``, ``caliper-disc-2dof``,
  ``seemann-hetzler-2dof``, ``wei-4dof``) with Coulomb or Stribeck friction, continuous
  or bursty groan, or steady sliding; returns a :class:`BenchRun`.
- :func:`measure` — what a sensor and converter (:class:`Chain`: mounting resonance,
  anti-alias filter, clock error, noise at an SNR, hum, offset, drift, unit,
  quantisation, printed time stamps) make of a truth; returns :class:`Measured`.
- :func:`matrix` — the test matrix's case descriptions (deterministic from a seed);
  :func:`make_case` runs one, :func:`write_case` / :func:`write_matrix` write recordings
  with a truth JSON beside each (``python benchmarks/make_matrix.py OUT/``).
"""

from __future__ import annotations

from groanlab.testbench.chain import Chain, Measured, measure
from groanlab.testbench.files import write_case, write_matrix
from groanlab.testbench.generator import BenchRun, generate
from groanlab.testbench.laws import LAW_PARAMS, SwitchLaw, switch_law
from groanlab.testbench.make import CaseData, make_case
from groanlab.testbench.matrix import CHAINS, DESIGNS, Case, matrix
from groanlab.testbench.topologies import TOPOLOGIES, Topology, scaled_params, topology
from groanlab.testbench.truth import GROAN_BAND_HZ, Truth

__all__ = ["CHAINS", "DESIGNS", "GROAN_BAND_HZ", "LAW_PARAMS", "TOPOLOGIES", "BenchRun", "Case",
           "CaseData", "Chain", "Measured", "SwitchLaw", "Topology", "Truth", "generate",
           "make_case", "matrix", "measure", "scaled_params", "switch_law", "topology",
           "write_case", "write_matrix"]
