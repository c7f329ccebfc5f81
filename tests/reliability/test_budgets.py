"""Resource budgets (issue 18, class 6): a small file never costs gigabytes.

Each bad file is made here: an MCAP whose one zstd chunk inflates to 1 GiB of zeros
(33 KB on disk), a MAT v5 variable of 4e7 zero doubles compressed to 0.3 MB, CSVs and
MCAPs declaring absurd rates or constant times. Runs go through the command line in a
child process whose peak RSS and CPU time are measured (the two small bombs under a 2 GB
address-space limit).
"""

from __future__ import annotations

import os
import resource
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from groanlab._util import limits
from groanlab.errors import GroanlabError, ResourceLimitError
from groanlab.recording import Signal

ROOT = Path(__file__).resolve().parents[2]
GIB = 2**30


def _record(op: int, content: bytes) -> bytes:
    return struct.pack("<BQ", op, len(content)) + content


def _string(text: str) -> bytes:
    return struct.pack("<I", len(text)) + text.encode()


def _zstd_zeros(n: int) -> bytes:
    import zstandard

    out = []
    comp = zstandard.ZstdCompressor(level=1).compressobj(size=n)
    block = bytes(1 << 20)
    for _ in range(n // len(block)):
        out.append(comp.compress(block))
    out.append(comp.flush())
    return b"".join(out)


def zero_chunk_mcap(path: Path, uncompressed: int) -> Path:
    """An MCAP of one zstd chunk that inflates to ``uncompressed`` zero bytes (no CRC)."""
    data = _zstd_zeros(uncompressed)
    chunk = (struct.pack("<QQQI", 0, 0, uncompressed, 0) + _string("zstd")
             + struct.pack("<Q", len(data)) + data)
    body = (b"\x89MCAP0\r\n" + _record(1, _string("") + _string("bomb"))
            + _record(6, chunk) + _record(15, struct.pack("<I", 0))
            + _record(2, struct.pack("<QQI", 0, 0, 0)) + b"\x89MCAP0\r\n")
    path.write_bytes(body)
    return path


def zero_matrix_mat(path: Path, n: int) -> Path:
    """A MAT v5 file holding one compressed n x 1 double matrix ``x`` of zeros."""
    def tag(kind: int, payload: bytes) -> bytes:
        return struct.pack("<II", kind, len(payload)) + payload + bytes(-len(payload) % 8)

    head = (tag(6, struct.pack("<II", 6, 0)) + tag(5, struct.pack("<ii", n, 1))
            + tag(1, b"x") + struct.pack("<II", 9, 8 * n))
    comp = zlib.compressobj(9)
    pieces = [comp.compress(struct.pack("<II", 14, len(head) - 0 + 8 * n)), comp.compress(head)]
    block = bytes(8 << 20)
    left = 8 * n
    while left:
        take = min(left, len(block))
        pieces.append(comp.compress(block[:take]))
        left -= take
    pieces.append(comp.flush())
    packed = b"".join(pieces)
    header = b"MATLAB 5.0 MAT-file, written by a test".ljust(116) + bytes(8) + \
        struct.pack("<H", 0x0100) + b"IM"
    path.write_bytes(header + struct.pack("<II", 15, len(packed)) + packed)
    return path


#: The address-space limit (``ulimit -v``) of the children of the small-bomb cases (bytes).
LIMIT_AS = 2 * 10**9


def _limited_address_space() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_AS, LIMIT_AS))


def run_measured(args: list[str], env: dict[str, str] | None = None, *,
                 limited: bool = False):
    """(exit code, stderr, peak RSS in MB, CPU s) of ``groanlab args`` in a child; with
    ``limited``, under an address-space limit of :data:`LIMIT_AS`.

    The peak is the child's own ``VmHWM``: ``ru_maxrss`` would carry the forking test
    process's peak over ``exec`` (Linux keeps it across both).

    CPU time (user + system, interpreter start included) rather than wall time: the
    shared test machine may be loaded many times over.
    """
    full_env = {**os.environ, "PYTHONPATH": str(ROOT), "GROANLAB_PROGRESS": "0", **(env or {})}
    code = ("import resource, sys\nfrom groanlab.cli import main\ntry:\n"
            "    rc = main(sys.argv[1:])\nexcept SystemExit as exc:\n    rc = exc.code\n"
            "use = resource.getrusage(resource.RUSAGE_SELF)\n"
            "hwm = next(ln for ln in open('/proc/self/status') if ln.startswith('VmHWM'))\n"
            "sys.stderr.write('\\nMEASURED %d %.2f\\n' % (int(hwm.split()[1]), "
            "use.ru_utime + use.ru_stime))\nsys.exit(rc)\n")
    proc = subprocess.run([sys.executable, "-c", code, *args], env=full_env, text=True,
                          capture_output=True, timeout=600,
                          preexec_fn=_limited_address_space if limited else None)
    err, _, measured = proc.stderr.rpartition("MEASURED ")
    rss_kib, cpu = measured.split()
    return proc.returncode, err.strip(), int(rss_kib) / 1024, float(cpu)


def _one_error(err: str, *words: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert all(w in lines[0] for w in words), lines[0]
    return lines[0]


# ---------------------------------------------------------------- the budget itself
def test_the_budget_is_100x_the_file_above_a_256_mb_floor_below_the_cap(monkeypatch):
    monkeypatch.delenv(limits.ENV_MAX_DECODED, raising=False)
    assert limits.decoded_limit(33_000) == 256 * 2**20
    assert limits.decoded_limit(10**6) == 256 * 2**20
    assert limits.decoded_limit(10**7) == 10**9
    assert limits.decoded_limit(10**8) == 10**10
    assert limits.decoded_limit(10**12) == 16 * GIB
    monkeypatch.setenv(limits.ENV_MAX_DECODED, "4G")
    assert limits.decoded_limit(33_000) == 4 * GIB
    monkeypatch.setenv(limits.ENV_MAX_DECODED, "2e9")
    assert limits.decoded_limit(10**12) == 2 * 10**9


@pytest.mark.parametrize("text", ["lots", "-5", "0", "nan", "inf", "4Q"])
def test_a_bad_budget_setting_names_the_variable(monkeypatch, text):
    monkeypatch.setenv(limits.ENV_MAX_DECODED, text)
    with pytest.raises(GroanlabError, match=limits.ENV_MAX_DECODED):
        limits.decoded_limit(1000)


def test_a_sample_count_beyond_the_limit_is_refused_before_allocating():
    sig = Signal("pad", np.zeros(10), "m/s^2", fs=1000.0)
    with pytest.raises(ResourceLimitError, match="resample of 'pad'"):
        sig.resample(1e15)
    with pytest.raises(GroanlabError, match="positive finite"):
        sig.resample(float("nan"))


# ---------------------------------------------------------------- MCAP
def test_a_33_kb_mcap_inflating_to_1_gib_is_refused_within_1_gb_and_10_s(tmp_path):
    path = zero_chunk_mcap(tmp_path / "bomb.mcap", GIB)
    assert path.stat().st_size < 100_000
    code, err, rss_mb, cpu = run_measured(["inspect", str(path)], limited=True)
    assert code == 2
    _one_error(err, str(path), "decoded-bytes budget", limits.ENV_MAX_DECODED)
    assert rss_mb < 1000 and cpu < 10, (rss_mb, cpu)


def test_a_zero_filled_chunk_costs_no_record_index(tmp_path):
    """200 MiB of zeros allowed by the budget: decompressed once, no per-record index
    (9-byte records of opcode 0 would be 23 million entries, 770 MB of index)."""
    path = zero_chunk_mcap(tmp_path / "zeros.mcap", 200 * 2**20)
    code, err, rss_mb, _ = run_measured(["inspect", str(path)],
                                        env={limits.ENV_MAX_DECODED: "1G"})
    assert code == 2 and "internal error" not in err, err
    _one_error(err, str(path))
    baseline = run_measured(["inspect", str(tmp_path / "missing.mcap")])[2]
    assert rss_mb - baseline < 200 * 1.05 + 60, (rss_mb, baseline)


def test_the_budget_variable_raises_the_limit(tmp_path):
    path = zero_chunk_mcap(tmp_path / "small.mcap", 8 * 2**20)
    code, err, _, _ = run_measured(["inspect", str(path)], env={limits.ENV_MAX_DECODED: "4M"})
    assert code == 2
    _one_error(err, "decoded-bytes budget of 4.19 MB", limits.ENV_MAX_DECODED)
    _, err, _, _ = run_measured(["inspect", str(path)], env={limits.ENV_MAX_DECODED: "64M"})
    assert "decoded-bytes budget" not in err


# ---------------------------------------------------------------- MAT v5
def test_a_mat_v5_variable_beyond_the_budget_is_refused_before_scipy(tmp_path):
    path = zero_matrix_mat(tmp_path / "bomb.mat", 4 * 10**7)  # 320 MB of doubles
    assert path.stat().st_size < 1_000_000
    code, err, rss_mb, cpu = run_measured(["inspect", str(path)], limited=True)
    assert code == 2
    _one_error(err, str(path), "decoded-bytes budget", limits.ENV_MAX_DECODED)
    assert rss_mb < 1000 and cpu < 10, (rss_mb, cpu)


# ---------------------------------------------------------------- sample counts
def _csv(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_a_declared_1e15_hz_csv_is_exit_2_for_analyze_and_view(tmp_path):
    rows = "\n".join(f"{np.sin(i):.6f}" for i in range(200))
    path = _csv(tmp_path / "fast.csv", f"# fs = 1e15\npad_accel\n{rows}\n")
    code, err, rss_mb, _ = run_measured(["analyze", str(path)])
    assert code == 2 and rss_mb < 1000
    _one_error(err, str(path), "Hz")
    code, err, _, _ = run_measured(["view", str(path), "--rrd", str(tmp_path / "o.rrd")])
    assert code in (0, 2) and "internal error" not in err, err


def test_identical_timestamps_are_exit_2_for_analyze(tmp_path):
    rows = "\n".join(f"1.0,{np.sin(i):.6f}" for i in range(200))
    path = _csv(tmp_path / "frozen.csv", f"t,pad_accel\n{rows}\n")
    code, err, _, _ = run_measured(["analyze", str(path)])
    assert code == 2
    _one_error(err, str(path), "timestamps are identical")


@pytest.mark.parametrize("rate", [1e-300, 1e300])
def test_absurd_mcap_rates_are_not_internal_errors_in_view(tmp_path, rate):
    from groanlab.io.mcap import batched as mcap_batched
    from groanlab.io.mcap import writer as mcap_write
    from groanlab.recording import Recording

    encode = mcap_batched.encode
    try:
        mcap_batched.encode = lambda t0, fs, *rest: encode(t0, rate, *rest)
        rec = Recording([Signal("pad", np.sin(np.arange(2000) * 0.1), "m/s^2", fs=1000.0,
                                meta={"role": "pad_accel"})], {})
        path = tmp_path / "rate.mcap"
        mcap_write.write_batched(rec, path, encoding="cdr", topic="/rig", batch_samples=500,
                                 compression="zstd", chunk_size=1 << 20)
    finally:
        mcap_batched.encode = encode
    code, err, _, _ = run_measured(["view", str(path), "--rrd", str(tmp_path / "o.rrd")])
    assert code in (0, 2) and "internal error" not in err and "Traceback" not in err, err
    if code == 2:
        _one_error(err, str(path))

