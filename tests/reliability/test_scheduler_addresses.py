"""Odd ``--scheduler`` addresses (issue 18, class 9): one ``error:`` line naming
``--scheduler`` and exit 2 before anything is connected or written; well-formed
addresses pass the check (and then connect, or fail with a one-line error)."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab._util.dask_address import DEFAULT_PORT, check_address, split_address
from groanlab.cli import main
from groanlab.errors import GroanlabError
from groanlab.io import write
from groanlab.recording import Recording, Signal

#: address -> words the error must contain.
ODD = {
    "localhost:8786": "expected None, 'serial', 'processes'",  # no scheme
    "http://127.0.0.1:8786": "dashboard",
    "https://127.0.0.1:8787": "dashboard",
    "inproc://x": "in-process only",
    "tcp://[::1": "closing ']'",
    "tcp://::1:8786": "brackets",
    "tcp://127.0.0.1:0": "port 0",
    "tcp://127.0.0.1:70000": "not in 1-65535",
    "tcp://127.0.0.1:": "not in 1-65535",
    "tcp://127.0.0.1:http": "not in 1-65535",
    "tcp://:8786": "no host",
    "tcp://127.0.0.1:8786/status": "path",
    "udp://127.0.0.1:8786": "unknown scheme",
    "tcp://no-such-host.invalid:8786": "does not resolve",
}


@pytest.mark.parametrize(("address", "expected"), [
    ("tcp://127.0.0.1:8786", ("tcp", "127.0.0.1", 8786)),
    ("tcp://[::1]:8787", ("tcp", "::1", 8787)),
    ("tls://[::1]", ("tls", "::1", DEFAULT_PORT)),
    ("TCP://localhost", ("tcp", "localhost", DEFAULT_PORT)),
    ("ws://127.0.0.1:9000/", ("ws", "127.0.0.1", 9000)),
])
def test_well_formed_addresses_split(address, expected):
    assert split_address(address) == expected
    assert check_address(address) == address  # loopback names resolve


@pytest.mark.parametrize("address", [a for a in ODD if "://" in a])
def test_odd_addresses_are_refused_naming_the_reason(address):
    with pytest.raises(GroanlabError, match="scheduler") as info:
        check_address(address)
    assert ODD[address] in str(info.value) and "\n" not in str(info.value)


def test_an_inproc_address_of_a_cluster_in_this_process_is_accepted():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address="127.0.0.1:0") as cluster:
        assert check_address(cluster.scheduler_address) == cluster.scheduler_address


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    folder = tmp_path_factory.mktemp("batch")
    t = np.arange(4000) / 1000.0
    for i in range(2):
        write(Recording([Signal("pad_accel", np.sin(2 * np.pi * (40 + i) * t), "m/s^2",
                                fs=1000.0)]), folder / f"run{i}.csv")
    return folder


@pytest.mark.parametrize("address", list(ODD))
def test_validate_of_a_batch_refuses_an_odd_scheduler_writing_nothing(
        address, batch, tmp_path, capsys):
    results, report = tmp_path / "results", tmp_path / "report"
    code = main(["validate", str(batch / "*.csv"), "--model", "minimal-1dof",
                 "--scheduler", address, "--results", str(results), "--report", str(report)])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if not ln.startswith("warning:")]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: --scheduler"), err
    assert ODD[address] in lines[0]
    assert not results.exists() and not report.exists()
