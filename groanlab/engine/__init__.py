"""The simulation engine: one numba kernel for every model of the lumped form.

See docs/architecture.md "Models (layer 2) and engine (layer 3)".
"""

from groanlab.engine.arrays import ModelArrays, jacobian, model_arrays, rhs
from groanlab.engine.simulate import simulate

__all__ = ["ModelArrays", "jacobian", "model_arrays", "rhs", "simulate"]
