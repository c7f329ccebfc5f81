"""The second process that compiles the loop's cold paths compiles what the loop calls."""

from __future__ import annotations

import multiprocessing
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import groanlab as gl
from groanlab.engine import kernel, precompile
from groanlab.engine.arrays import model_arrays
from groanlab.engine.loop import integrate

ROOT = Path(__file__).resolve().parents[2]


def _cached(fn, sig) -> bool:
    cache = fn._cache
    return cache._index_key(sig, fn.targetctx.codegen()) in cache._cache_file._load_index()


def _loop_signature(model):
    args = kernel.arguments(model_arrays(model), np.zeros(2 * model.n_dof), t_end=1.0, fs=1.0,
                            method="auto", tolerances=kernel.Tolerances(),
                            outputs=kernel.Outputs())
    return tuple(integrate.typeof_pyval(a) for a in args)


def test_the_cold_paths_are_compiled_for_the_types_the_loop_calls_them_with():
    model = gl.preset("minimal-1dof", friction="tanh-exp")
    gl.trajectory(model, duration=0.01, fs=1000.0)  # the loop compiled, or loaded from the cache
    paths = precompile.cold_paths()
    assert len(paths) == 9 and set(precompile.SECOND) < set(paths)
    for fn, sig in paths.values():
        # compiled with the loop in this process, or cached by the process that compiled it
        assert sig in fn.overloads or _cached(fn, sig), fn.__name__


def test_nothing_is_started_for_a_loop_compiled_or_cached_or_when_turned_off(monkeypatch):
    model = gl.preset("wheel-2dof")
    gl.trajectory(model, duration=0.01, fs=1000.0)
    signature = _loop_signature(model)
    assert precompile.loop_is_cached(signature)  # numba's index on disk, read as numba reads it
    assert precompile.start(signature) is None
    # a shape no kernel was compiled for (3 DOF, 7 contacts): not in the cache
    never = (*signature[:-1], integrate.typeof_pyval(kernel.sizes_of(6, 7, specialised=True)))
    assert not precompile.loop_is_cached(never)
    monkeypatch.setenv(precompile.SWITCH, "0")
    assert precompile.start(signature) is None


def _started_in_a_worker(signature) -> bool:
    helper = precompile.start(signature)
    precompile.stop(helper)
    return helper is not None


def test_a_worker_of_a_pool_starts_no_second_process():
    model = gl.preset("wheel-2dof")
    gl.trajectory(model, duration=0.01, fs=1000.0)
    signature = _loop_signature(model)
    never = (*signature[:-1], integrate.typeof_pyval(kernel.sizes_of(6, 7, specialised=True)))
    assert not precompile.loop_is_cached(never)  # a first compile: this process would start one
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        assert pool.submit(_started_in_a_worker, never).result(timeout=300) is False


@pytest.mark.parametrize("command", ["COMMAND", "WARM_COMMAND"])
def test_the_second_and_warm_up_processes_run_to_the_end_on_a_warm_cache(command):
    gl.trajectory(gl.preset("minimal-1dof"), duration=0.01, fs=1000.0)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", getattr(precompile, command)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stderr == ""


def test_a_warm_up_is_not_started_for_a_cached_loop_and_is_waited_for():
    model = gl.preset("wheel-2dof")
    gl.trajectory(model, duration=0.01, fs=1000.0)
    assert precompile.warm_up() is None  # the loop is in the cache: nothing to compile
    # the first start() waits for a warm-up under way (here a stand-in that ends in 1 s)
    stand_in = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1)"])
    precompile._WARMING.append(stand_in)
    assert precompile.start(_loop_signature(model)) is None
    assert stand_in.poll() == 0 and precompile._WARMING == []
