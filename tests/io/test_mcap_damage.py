"""Damaged MCAP files: truncation, CRC, bad magic, unknown encodings, bad schemas, bombs."""

from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from groanlab.errors import DataQualityWarning, FormatError, GroanlabError, RecoveryWarning
from groanlab.io import mcap
from groanlab.io.mcap import batched as mcap_batched
from groanlab.io.mcap.writer import IMU_SCHEMA_TEXT, imu_payloads

N_MESSAGES = 300
T0_NS = 1_600_000_000_000_000_000


def _imu_file(path, *, compression=CompressionType.NONE, n=N_MESSAGES, extra=None):
    """``n`` Imu messages on /pad/imu (linear_acceleration.x = message number)."""
    t_ns = T0_NS + np.arange(n, dtype=np.int64) * 1_000_000
    rows = imu_payloads(t_ns, {"linear_acceleration.x": np.arange(n, dtype=float)}, "pad")
    with open(path, "wb") as fh:
        writer = McapWriter(fh, chunk_size=4096, compression=compression)
        writer.start()
        sid = writer.register_schema("sensor_msgs/msg/Imu", "ros2msg", IMU_SCHEMA_TEXT.encode())
        cid = writer.register_channel("/pad/imu", "cdr", sid)
        if extra is not None:
            extra(writer)
        for i, row in enumerate(rows):
            writer.add_message(cid, log_time=int(t_ns[i]), publish_time=int(t_ns[i]),
                               data=row.tobytes())
        writer.finish()
    return rows


def _read(path, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = mcap.read(path, **kwargs)
    return rec, [str(w.message) for w in caught if issubclass(w.category, Warning)]


def test_truncated_mid_chunk_recovers_every_complete_message(tmp_path):
    full = tmp_path / "full.mcap"
    rows = _imu_file(full)
    data = full.read_bytes()
    # independent count: where each message's payload ends in the (uncompressed) file
    ends = [data.index(row.tobytes()) + row.size for row in rows]
    cut = (ends[170] + ends[171]) // 2  # inside message 171, mid-chunk
    damaged = tmp_path / "cut.mcap"
    damaged.write_bytes(data[:cut])
    expected = sum(end <= cut for end in ends)
    rec, caught = _read(damaged)
    values = rec["/pad/imu:linear_acceleration.x"].values
    assert values.size == expected == 171
    np.testing.assert_array_equal(values, np.arange(expected))
    assert any(f"file truncated at byte {cut}" in w and "read 171 complete messages" in w
               and "the rest of chunk" in w for w in caught)
    with pytest.raises(FormatError, match="truncated"):
        mcap.read(damaged, strict=True)


def test_truncated_compressed_chunk_keeps_earlier_chunks(tmp_path):
    full = tmp_path / "z.mcap"
    _imu_file(full, compression=CompressionType.ZSTD)
    with open(full, "rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    target = chunks[len(chunks) // 2]
    cut = target.chunk_start_offset + target.chunk_length // 2
    before = sum(1 for c in chunks if c.chunk_start_offset + c.chunk_length <= cut)
    with open(full, "rb") as fh:
        reader = make_reader(fh)
        complete = sum(1 for _, _, m in reader.iter_messages()
                       if m.log_time <= chunks[before - 1].message_end_time)
    damaged = tmp_path / "zcut.mcap"
    damaged.write_bytes(full.read_bytes()[:cut])
    rec, caught = _read(damaged)
    values = rec["/pad/imu:linear_acceleration.x"].values
    assert values.size >= complete
    np.testing.assert_array_equal(values, np.arange(values.size))
    assert any("truncated" in w for w in caught)


def test_bad_magic(tmp_path):
    path = tmp_path / "bad.mcap"
    _imu_file(path)
    data = bytearray(path.read_bytes())
    data[6:8] = b"\n\x01"  # line endings rewritten, as in keelson__klog_2024-05-15.mcap
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError, match="bad magic"):
        mcap.read(path)


def test_crc_failure_skips_that_chunk(tmp_path):
    path = tmp_path / "crc.mcap"
    _imu_file(path)
    with open(path, "rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    bad = chunks[1]
    data = bytearray(path.read_bytes())
    data[bad.chunk_start_offset + bad.chunk_length - 100] ^= 0xFF  # inside a payload
    path.write_bytes(bytes(data))
    rec, caught = _read(path)
    with open(path, "rb") as fh:
        in_bad = sum(1 for *_, m in make_reader(fh).iter_messages()
                     if bad.message_start_time <= m.log_time <= bad.message_end_time)
    assert rec["/pad/imu:linear_acceleration.x"].n == N_MESSAGES - in_bad
    assert any("chunk 1" in w and "CRC" in w for w in caught)
    with pytest.raises(FormatError, match="CRC"):
        mcap.read(path, strict=True)


def _unknown_channel(writer):
    sid = writer.register_schema("channelA::123", "data_tamer", b"\x01\x02")
    cid = writer.register_channel("/tamer", "data_tamer", sid)
    writer.add_message(cid, log_time=T0_NS, publish_time=T0_NS, data=b"\x00" * 16)


def test_unknown_encoding_beside_readable_channels(tmp_path):
    path = tmp_path / "mixed.mcap"
    _imu_file(path, extra=_unknown_channel)
    rec, caught = _read(path)
    assert rec["/pad/imu:linear_acceleration.x"].n == N_MESSAGES
    assert any("/tamer" in w and "'data_tamer'" in w for w in caught)


def test_unknown_encoding_alone_is_an_error(tmp_path):
    path = tmp_path / "tamer.mcap"
    with open(path, "wb") as fh:
        writer = McapWriter(fh)
        writer.start()
        _unknown_channel(writer)
        writer.finish()
    with pytest.raises(FormatError, match=r"no readable channel: topic /tamer: unsupported "
                                          r"message encoding 'data_tamer'"):
        mcap.read(path)


def _garbage_imu(writer, n=5):
    sid = writer.register_schema("sensor_msgs/msg/Imu", "ros2msg", IMU_SCHEMA_TEXT.encode())
    cid = writer.register_channel("/liar", "cdr", sid)
    for i in range(n):
        writer.add_message(cid, log_time=T0_NS + i, publish_time=0, data=b"\x00\x01\x00\x00xyz")


def test_schema_not_matching_messages(tmp_path):
    path = tmp_path / "liar.mcap"
    _imu_file(path, extra=_garbage_imu)
    rec, caught = _read(path)
    assert "/pad/imu:linear_acceleration.x" in rec and not any("/liar" in n for n in rec.names)
    assert any("topic /liar: none of its 5 messages match schema 'sensor_msgs/msg/Imu'" in w
               for w in caught)
    only = tmp_path / "only_liar.mcap"
    with open(only, "wb") as fh:
        writer = McapWriter(fh)
        writer.start()
        _garbage_imu(writer)
        writer.finish()
    with pytest.raises(FormatError, match="topic /liar: none of its 5 messages match"):
        mcap.read(only)


def test_chunk_claiming_a_terabyte_is_refused(tmp_path):
    path = tmp_path / "bomb.mcap"
    _imu_file(path)
    data = bytearray(path.read_bytes())
    with open(path, "rb") as fh:
        first = min(c.chunk_start_offset for c in make_reader(fh).get_summary().chunk_indexes)
    data[first + 9 + 16:first + 9 + 24] = struct.pack("<Q", 10**12)  # uncompressed_size
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError, match="claims 1000000000000 bytes uncompressed"):
        mcap.read(path)


def test_batch_claiming_1e12_samples_is_refused(tmp_path):
    payload = bytearray(mcap_batched.encode(0, 1000.0, ["a"], ["m"], np.zeros((1, 4))))
    # the u32 count of data, then 4 pad bytes to align the float64 block to 8
    count_at = len(payload) - 4 * 8 - 8
    assert struct.unpack_from("<I", payload, count_at)[0] == 4
    payload[count_at:count_at + 4] = struct.pack("<I", 2**32 - 1)
    path = tmp_path / "huge.mcap"
    with open(path, "wb") as fh:
        writer = McapWriter(fh)
        writer.start()
        sid = writer.register_schema(mcap_batched.SCHEMA_NAME, "ros2msg",
                                     mcap_batched.SCHEMA_TEXT.encode())
        cid = writer.register_channel("/b", "cdr", sid)
        writer.add_message(cid, log_time=1, publish_time=1, data=bytes(payload))
        writer.finish()
    with pytest.raises(FormatError, match="claims 4294967295 items"):
        mcap.read(path)


@pytest.fixture(scope="module")
def small_mcap(tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz") / "small.mcap"
    _imu_file(path, n=40, compression=CompressionType.ZSTD)
    return path.read_bytes()


def _mutations():
    return st.tuples(st.integers(0, 10**9), st.lists(
        st.tuples(st.integers(0, 10**9), st.integers(0, 7)), max_size=4))


def _read_mutated(blob: bytes, tmp_path, cut: int, flips) -> None:
    """Read ``blob`` cut at ``cut`` (mod its size) with ``flips`` bits flipped."""
    data = bytearray(blob)
    for pos, bit in flips:
        data[pos % len(data)] ^= 1 << bit
    path = tmp_path / "fuzzed.mcap"
    path.write_bytes(bytes(data[:cut % (len(data) + 1)]) or b"\x00")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RecoveryWarning)
            warnings.simplefilter("ignore", DataQualityWarning)
            mcap.read(path)
    except GroanlabError:
        pass


@settings(max_examples=2000, deadline=None,  # "a few thousand inputs in CI" (issue 10)
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation=_mutations())
def test_truncations_and_bit_flips_raise_only_groanlab_errors(small_mcap, tmp_path, mutation):
    _read_mutated(small_mcap, tmp_path, *mutation)


@pytest.mark.slow
@settings(max_examples=50000, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation=_mutations())
def test_fuzz_long_run(small_mcap, tmp_path, mutation):
    """The longer run before a release: ``pytest -m slow -k fuzz_long_run``."""
    _read_mutated(small_mcap, tmp_path, *mutation)


def test_unchunked_file_without_summary(tmp_path):
    """Messages outside chunks, no summary: found by the linear scan, truncation counted."""
    path = tmp_path / "loose.mcap"
    t_ns = T0_NS + np.arange(50, dtype=np.int64) * 1_000_000
    rows = imu_payloads(t_ns, {"linear_acceleration.x": np.arange(50.0)}, "p")
    with open(path, "wb") as fh:
        writer = McapWriter(fh, use_chunking=False, index_types=IndexType.NONE,
                            repeat_channels=False, repeat_schemas=False, use_statistics=False,
                            use_summary_offsets=False)
        writer.start()
        sid = writer.register_schema("sensor_msgs/msg/Imu", "ros2msg", IMU_SCHEMA_TEXT.encode())
        cid = writer.register_channel("/pad/imu", "cdr", sid)
        for i, row in enumerate(rows):
            writer.add_message(cid, log_time=int(t_ns[i]), publish_time=0, data=row.tobytes())
        writer.finish()
    rec, caught = _read(path)
    assert rec["/pad/imu:linear_acceleration.x"].n == 50 and not caught
    assert rec.meta["mcap"] == {"indexed": False, "chunks": 0, "chunks_decoded": 0,
                                "messages_decoded": 50, "channels_decoded": 1}
    data = path.read_bytes()
    cut = data.index(rows[30].tobytes()) + 10  # inside message 30
    path.write_bytes(data[:cut])
    rec, caught = _read(path)
    np.testing.assert_array_equal(rec["/pad/imu:linear_acceleration.x"].values, np.arange(30.0))
    assert any(f"file truncated at byte {cut}" in w and "read 30 complete messages" in w
               for w in caught)


def _mixed_imu_file(path, tail_every: int, garbage_every: int) -> None:
    """100 Imu messages; every ``tail_every``-th has 8 stray trailing bytes (the fast path
    declines it, mcap_ros2 decodes it) and every ``garbage_every``-th is garbage (0: none)."""
    t_ns = T0_NS + np.arange(100, dtype=np.int64) * 1_000_000
    rows = imu_payloads(t_ns, {"linear_acceleration.x": np.arange(100.0)}, "pad")
    with open(path, "wb") as fh:
        writer = McapWriter(fh, chunk_size=2048)
        writer.start()
        sid = writer.register_schema("sensor_msgs/msg/Imu", "ros2msg", IMU_SCHEMA_TEXT.encode())
        cid = writer.register_channel("/pad/imu", "cdr", sid)
        for i, row in enumerate(rows):
            data = row.tobytes() + (b"\x00" * 8 if tail_every and i % tail_every == 3 else b"")
            if garbage_every and i % garbage_every == 5:
                data = b"\x00\x01\x00\x00\x01"
            writer.add_message(cid, log_time=int(t_ns[i]), publish_time=0, data=data)
        writer.finish()


def test_fast_and_general_paths_mix_in_one_topic(tmp_path):
    path = tmp_path / "mixed.mcap"
    _mixed_imu_file(path, tail_every=10, garbage_every=0)
    rec, caught = _read(path)
    np.testing.assert_array_equal(rec["/pad/imu:linear_acceleration.x"].values, np.arange(100.0))
    assert not caught
    _mixed_imu_file(path, tail_every=0, garbage_every=20)
    rec, caught = _read(path)
    kept = [i for i in range(100) if i % 20 != 5]
    np.testing.assert_array_equal(rec["/pad/imu:linear_acceleration.x"].values, kept)
    np.testing.assert_allclose(rec["/pad/imu:linear_acceleration.x"].t, np.array(kept) * 1e-3)
    assert any("topic /pad/imu: skipped 5 messages that do not match schema" in w
               for w in caught)
