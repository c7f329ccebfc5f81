"""The two forms of the kernel: one for every shape (single runs), one per shape (sweeps)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import groanlab as gl
from groanlab.engine import kernel
from groanlab.engine.arrays import model_arrays
from groanlab.engine.kernel import F_REJECTED, F_RHS, F_STEPS, F_STIFF_STEPS, Outputs, Tolerances
from groanlab.engine.simulate import resolve_method


def _run(model, duration, fs, specialised, rtol=1e-8):
    ns = math.floor(duration * fs + 1e-9) + 1
    return kernel.run(model_arrays(model), np.zeros(2 * model.n_dof), t_end=(ns - 1) / fs,
                      fs=fs, method=resolve_method(model), tolerances=Tolerances(rtol, rtol * 1e-4),
                      outputs=Outputs(samples=ns, full=True, transitions=1000),
                      specialised=specialised)


@pytest.mark.parametrize("friction", ["coulomb", "tanh-exp"])
def test_both_kernels_take_the_same_steps_to_the_same_states(friction):
    model = gl.preset("minimal-1dof", friction=friction)
    generic, special = (_run(model, 2.0, 500.0, s) for s in (False, True))
    for k in (F_STEPS, F_REJECTED, F_RHS, F_STIFF_STEPS):
        assert generic.feat[k] == special.feat[k]
    assert generic.ev.shape[0] > 4
    # both forms compile the same operations in the same order (no FMA contraction, no
    # reassociation), so they round alike: the same numbers to the last bit
    for name in ("out_y", "out_a", "out_r", "out_s", "ev", "feat"):
        assert np.array_equal(getattr(generic, name), getattr(special, name), equal_nan=True)


def test_a_sweep_job_runs_its_shape_on_the_specialised_kernel_only_inside():
    model = gl.preset("minimal-1dof")
    arrays = model_arrays(model)
    assert kernel.for_sweep(len, arrays, kernel.SPECIALISE_FROM - 1) is len
    job = kernel.for_sweep(_shapes_inside, arrays, kernel.SPECIALISE_FROM)
    assert (2, 1) in kernel._ENTRY  # compiled when the sweep starts
    assert job() == {(2, 1): 1} and kernel._SPECIALISED_SHAPES == {}
    assert pickle.loads(pickle.dumps(job)) == job


def _shapes_inside():
    return dict(kernel._SPECIALISED_SHAPES)
