"""parallel_map and the progress bar: order, errors, local pool and a real Dask cluster."""

from __future__ import annotations

import io
import math
import os

import pytest

from groanlab._util import progress
from groanlab._util.parallel import parallel_map, usable_cpus
from groanlab.errors import GroanlabError, ParameterError


def square(x):
    return x * x


def pid_and_square(x):
    return os.getpid(), x * x


def blas_threads(_):
    from threadpoolctl import threadpool_info

    return [pool["num_threads"] for pool in threadpool_info()
            if pool["user_api"] == "blas"]


def fail_on_seven(x):
    if x == 7:
        raise ValueError(f"seven is bad: {x}")
    return x


def bad_parameter_on_three(x):
    if x == 3:
        raise ParameterError("parameter k1: must be > 0")
    return x


def test_serial_and_empty():
    assert parallel_map(square, []) == []
    assert parallel_map(square, range(5), scheduler="serial") == [0, 1, 4, 9, 16]
    assert parallel_map(square, [3], workers=4) == [9]


def test_local_pool_keeps_input_order_and_uses_processes():
    values = list(range(40))
    out = parallel_map(pid_and_square, values, workers=2, chunksize=3, progress=None)
    assert [v for _, v in out] == [x * x for x in values]
    if usable_cpus() >= 2:
        assert len({pid for pid, _ in out}) >= 1
        assert all(pid != os.getpid() for pid, _ in out)


def test_pool_workers_run_blas_on_one_thread():
    # numpy and scipy each load an OpenBLAS; the parent keeps its own thread count
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401

    parent = blas_threads(None)
    out = parallel_map(blas_threads, range(4), workers=2, chunksize=1, progress=None)
    assert all(threads and set(threads) == {1} for threads in out)
    assert blas_threads(None) == parent


def test_exception_names_the_failing_item():
    with pytest.raises(ValueError, match="seven is bad") as info:
        parallel_map(fail_on_seven, range(12), workers=2, chunksize=2)
    assert info.value.item_index == 7 and info.value.item == 7
    assert any("item 7 (7)" in note for note in info.value.__notes__)


def test_groanlab_error_keeps_class_and_gets_item_in_message():
    with pytest.raises(ParameterError, match=r"item 3 \(3\): parameter k1"):
        parallel_map(bad_parameter_on_three, range(6), scheduler="serial")


def refuse_paths(path):
    raise GroanlabError(f"cannot read {path.name}")


def test_a_path_item_is_named_by_its_path_not_its_repr(tmp_path):
    item = tmp_path / "run 1.csv"
    with pytest.raises(GroanlabError) as info:
        parallel_map(refuse_paths, [item], scheduler="serial")
    assert str(info.value) == f"item 0 ({item}): cannot read run 1.csv"
    assert "PosixPath" not in str(info.value) and "WindowsPath" not in str(info.value)


@pytest.mark.parametrize("kwargs, match", [
    ({"workers": 0}, "workers"), ({"chunksize": 0}, "chunksize"),
    ({"scheduler": "nowhere"}, "scheduler"), ({"scheduler": 3.5}, "scheduler"),
])
def test_bad_options_raise_groanlab_error(kwargs, match):
    with pytest.raises(GroanlabError, match=match):
        parallel_map(square, range(3), **kwargs)


def test_unreachable_scheduler_is_a_one_line_error(monkeypatch):
    monkeypatch.setattr("groanlab._util.parallel.CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(GroanlabError, match="cannot connect"):
        parallel_map(square, range(3), scheduler="tcp://127.0.0.1:9")


def test_dask_local_cluster_gives_the_same_results():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        values = [0.1 * i for i in range(30)]
        by_client = parallel_map(math.sin, values, scheduler=client, chunksize=4)
        by_address = parallel_map(math.sin, values, scheduler=cluster.scheduler_address)
        assert by_client == by_address == [math.sin(v) for v in values]
        with pytest.raises(ValueError, match="seven") as info:
            parallel_map(fail_on_seven, range(10), scheduler=client)
        assert info.value.item_index == 7


def test_progress_silent_when_not_a_tty(monkeypatch):
    monkeypatch.delenv("GROANLAB_PROGRESS", raising=False)
    stream = io.StringIO()
    assert not progress.enabled("x", stream=stream)
    with progress.bar(3, "sweep", stream=stream) as bar:
        for _ in range(3):
            bar.update(1)
    assert stream.getvalue() == ""


def test_progress_forced_on_and_off(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setenv("GROANLAB_PROGRESS", "1")
    assert progress.enabled("x", stream=stream)
    assert not progress.enabled(None, stream=stream)
    with progress.bar(2, "sweep", stream=stream) as bar:
        bar.update(2)
    assert "sweep" in stream.getvalue()
    monkeypatch.setenv("GROANLAB_PROGRESS", "0")
    assert not progress.enabled("x", stream=stream)
