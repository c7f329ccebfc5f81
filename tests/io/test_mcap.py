"""MCAP reader and writers: decoding against the mcap library, round trips, windows, channels."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer

from groanlab.errors import ChannelError, DataQualityWarning, GroanlabError
from groanlab.io import mcap
from groanlab.io.mcap import batched as mcap_batched
from groanlab.io.mcap.writer import IMU_SCHEMA_TEXT
from groanlab.recording import Recording, Signal

T0_NS = 1_700_000_000_123_456_789

VECTOR3_STAMPED = IMU_SCHEMA_TEXT.split("=" * 80 + "\n", 1)[1].replace(
    "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n" + "=" * 80 + "\n",
    "")
VECTOR3_STAMPED = "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n" + "=" * 80 + "\n" \
    + VECTOR3_STAMPED
FLOAT64_MULTI_ARRAY = """\
MultiArrayLayout layout
float64[] data
================================================================================
MSG: std_msgs/MultiArrayLayout
MultiArrayDimension[] dim
uint32 data_offset
================================================================================
MSG: std_msgs/MultiArrayDimension
string label
uint32 size
uint32 stride
"""


def _imu_message(i: int, stamp_ns: int) -> dict:
    vec = {"x": 0.1 * i, "y": -0.2 * i, "z": 9.81 + 0.001 * i}
    return {"header": {"stamp": {"sec": stamp_ns // 10**9, "nanosec": stamp_ns % 10**9},
                       "frame_id": "f" * (i % 11)},  # every alignment case
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            "orientation_covariance": [float(i)] * 9,
            "angular_velocity": {"x": 0.5 * i, "y": 0.0, "z": -1.0},
            "angular_velocity_covariance": [0.0] * 9,
            "linear_acceleration": vec,
            "linear_acceleration_covariance": [0.0] * 9}


def _library_columns(path, topic: str) -> tuple[list, dict[str, list[float]]]:
    """(stamps ns, field -> values) decoded by mcap + mcap_ros2, independently of groanlab."""
    stamps, cols = [], {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=[topic]):
            stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
            for name in ("linear_acceleration", "angular_velocity"):
                for axis in "xyz":
                    cols.setdefault(f"{name}.{axis}", []).append(getattr(getattr(msg, name), axis))
    return stamps, cols


@pytest.fixture
def imu_file(tmp_path):
    """400 Imu messages at 1 kHz on /pad/imu; stamps lead the log time by 3 ms."""
    path = tmp_path / "imu.mcap"
    with open(path, "wb") as fh:
        writer = Ros2Writer(fh, chunk_size=4096)
        schema = writer.register_msgdef("sensor_msgs/msg/Imu", IMU_SCHEMA_TEXT)
        for i in range(400):
            stamp = T0_NS + i * 1_000_000
            writer.write_message("/pad/imu", schema, _imu_message(i, stamp),
                                 log_time=stamp + 3_000_000)
        writer.finish()
    return path


def test_imu_fast_path_matches_mcap_ros2(imu_file):
    rec = mcap.read(imu_file)
    stamps, cols = _library_columns(imu_file, "/pad/imu")
    assert rec.meta["time_source"] == "header.stamp"
    assert rec.start_ns == stamps[0]
    for field, values in cols.items():
        sig = rec[f"/pad/imu:{field}"]
        np.testing.assert_array_equal(sig.values, values)
        np.testing.assert_allclose(sig.t, (np.array(stamps) - stamps[0]) * 1e-9, atol=1e-12)
    assert rec["/pad/imu:linear_acceleration.z"].unit == "m/s^2"
    assert rec["/pad/imu:angular_velocity.x"].unit == "rad/s"
    assert rec["/pad/imu:linear_acceleration.x"].fs == pytest.approx(1000.0)
    assert len(rec) == 37  # every float64 field of Imu; the stamp is the time, not a channel
    assert rec.meta["mcap"]["chunks"] > 5


def test_big_endian_cdr_decodes_like_little_endian(tmp_path):
    import struct

    fields = [float(k) + 0.25 for k in range(37)]
    payloads = {
        "<": b"\x00\x01\x00\x00" + struct.pack("<iII", 12, 34, 4) + b"abc\x00" + struct.pack(
            "<37d", *fields),
        ">": b"\x00\x00\x00\x00" + struct.pack(">iII", 12, 34, 4) + b"abc\x00" + struct.pack(
            ">37d", *fields),
    }
    for order, payload in payloads.items():
        path = tmp_path / f"imu{order == '>'}.mcap"
        with open(path, "wb") as fh:
            writer = McapWriter(fh)
            writer.start()
            sid = writer.register_schema("sensor_msgs/msg/Imu", "ros2msg",
                                         IMU_SCHEMA_TEXT.encode())
            cid = writer.register_channel("/imu", "cdr", sid)
            writer.add_message(cid, log_time=5, publish_time=5, data=payload)
            writer.finish()
        rec = mcap.read(path)
        assert rec.start_ns == 12 * 10**9 + 34
        assert rec["/imu:linear_acceleration.z"].values[0] == fields[27]
        assert rec["/imu:orientation.x"].values[0] == fields[0]


def test_vector3_and_multiarray(tmp_path):
    path = tmp_path / "mixed.mcap"
    with open(path, "wb") as fh:
        writer = Ros2Writer(fh)
        vec = writer.register_msgdef("geometry_msgs/msg/Vector3Stamped", VECTOR3_STAMPED)
        arr = writer.register_msgdef("std_msgs/msg/Float64MultiArray", FLOAT64_MULTI_ARRAY)
        for i in range(20):
            t = T0_NS + i * 10**7
            writer.write_message("/disc/vec", vec, {
                "header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": "d"},
                "vector": {"x": i, "y": 2.0 * i, "z": -i}}, log_time=t)
            writer.write_message("/rig/array", arr, {
                "layout": {"dim": [], "data_offset": 0}, "data": [i, i + 0.5, i * i, -1.0]},
                log_time=t)
            writer.write_message("/rig/dims", arr, {
                "layout": {"dim": [{"label": "ch", "size": 2, "stride": 2}], "data_offset": 0},
                "data": [i, -i]}, log_time=t)
        writer.finish()
    rec = mcap.read(path)
    np.testing.assert_array_equal(rec["/disc/vec:vector.y"].values, 2.0 * np.arange(20))
    np.testing.assert_array_equal(rec["/rig/array:data[2]"].values, np.arange(20) ** 2)
    np.testing.assert_array_equal(rec["/rig/array:layout.data_offset"].values, np.zeros(20))
    # a non-empty layout.dim goes through the general mcap_ros2 path
    np.testing.assert_array_equal(rec["/rig/dims:data[1]"].values, -np.arange(20))
    np.testing.assert_array_equal(rec["/rig/dims:layout.dim[0].size"].values, np.full(20, 2.0))
    assert rec["/rig/array:data[0]"].meta["time_source"] == "log_time"
    assert rec["/disc/vec:vector.x"].meta["time_source"] == "header.stamp"
    assert rec.meta["time_source"].startswith("mixed")


def _uniform_recording(n=5000, fs=10_000.0) -> Recording:
    t = np.arange(n) / fs
    return Recording([
        Signal("pad_accel", np.sin(2 * np.pi * 80 * t), "m/s^2", fs=fs,
               meta={"role": "pad_accel"}),
        Signal("disc_accel", np.cos(2 * np.pi * 13 * t) * 0.5, "m/s^2", fs=fs,
               meta={"role": "disc_accel"}),
    ], {"start_ns": T0_NS})


@pytest.mark.parametrize(("schema", "compression"), [
    ("batched", "zstd"), ("batched", "lz4"), ("batched", "none"), ("json-batched", "zstd")])
def test_batched_round_trip(tmp_path, schema, compression):
    rec = _uniform_recording()
    path = tmp_path / f"{schema}.mcap"
    mcap.write(rec, path, schema=schema, batch_samples=700, topic="/rig/batch",
               compression=compression, chunk_size=20_000)
    back = mcap.read(path)
    assert back.names == ["/rig/batch:pad_accel", "/rig/batch:disc_accel"]
    assert back.start_ns == T0_NS
    assert back.meta["time_source"] == "t0_ns"
    for sig in rec:
        got = back[f"/rig/batch:{sig.name}"]
        np.testing.assert_array_equal(got.values, sig.values)
        assert got.fs == sig.fs and got.t0 == 0.0 and got.unit == "m/s^2"
    assert back.meta["mcap"]["chunks"] > 1


@pytest.mark.parametrize("schema", ["batched", "json-batched"])
def test_batched_channels_keep_their_roles(tmp_path, schema):
    rec = Recording([
        Signal("a_caliper", np.linspace(0, 1, 50), "m/s^2", fs=100.0, meta={"role": "pad_accel"}),
        Signal("a_rotor", np.linspace(1, 0, 50), "m/s^2", fs=100.0, meta={"role": "disc_accel"}),
        Signal("temperature", np.ones(50), "1", fs=100.0)], {"start_ns": T0_NS})
    path = tmp_path / "roles.mcap"
    mcap.write(rec, path, schema=schema)
    back = mcap.read(path)
    assert back.roles == {"pad_accel": "/groanlab/batch:a_caliper",
                            "disc_accel": "/groanlab/batch:a_rotor"}
    with open(path, "rb") as fh:  # stored where other tools see it: the channel metadata
        (channel,) = make_reader(fh).get_summary().channels.values()
    assert json.loads(channel.metadata[mcap_batched.ROLES_KEY]) == {
        "a_caliper": "pad_accel", "a_rotor": "disc_accel"}


def test_channel_metadata_that_is_damaged_or_foreign_is_ignored():
    from groanlab.io.mcap.records import parse_channel

    head = (b"\x01\x00\x01\x00" + len(b"/t").to_bytes(4, "little") + b"/t"
            + len(b"cdr").to_bytes(4, "little") + b"cdr")
    pairs = (len(b"k").to_bytes(4, "little") + b"k" + len(b"v").to_bytes(4, "little") + b"v")
    good = head + len(pairs).to_bytes(4, "little") + pairs
    assert parse_channel(memoryview(good), 0, len(good), "x").metadata == (("k", "v"),)
    cut = good[:-1]  # the map runs past the record: ignored, the channel kept
    channel = parse_channel(memoryview(cut), 0, len(cut), "x")
    assert channel.topic == "/t" and channel.metadata == ()
    assert mcap_batched.roles_from_metadata([(mcap_batched.ROLES_KEY, "{not json")]) == {}
    assert mcap_batched.roles_from_metadata(
        [(mcap_batched.ROLES_KEY, '{"a": "pad_accel", "b": "no-such-role"}')]) == {
        "a": "pad_accel"}


def test_batched_units_converted_to_si(tmp_path):
    rec = Recording([Signal("acc", [1.0, 2.0, 3.0], "g", fs=100.0)], {"start_ns": 0})
    path = tmp_path / "g.mcap"
    mcap.write(rec, path)
    back = mcap.read(path)["/groanlab/batch:acc"]
    assert back.unit == "m/s^2"
    np.testing.assert_allclose(back.values, [9.80665, 19.6133, 29.41995])


def test_batched_decodes_with_mcap_ros2_too(tmp_path):
    rec = _uniform_recording(n=300)
    path = tmp_path / "b.mcap"
    mcap.write(rec, path, batch_samples=100)
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        msgs = [m for *_, m in reader.iter_decoded_messages()]
    assert len(msgs) == 3 and list(msgs[0].names) == ["pad_accel", "disc_accel"]
    np.testing.assert_array_equal(msgs[1].data[:100], rec["pad_accel"].values[100:200])


def test_imu_round_trip(tmp_path):
    rec = _uniform_recording(n=2000)
    path = tmp_path / "imu.mcap"
    mcap.write(rec, path, schema="imu")
    back = mcap.read(path)
    for topic, sig in (("/pad/imu", rec["pad_accel"]), ("/disc/imu", rec["disc_accel"])):
        got = back[f"{topic}:linear_acceleration.x"]
        np.testing.assert_array_equal(got.values, sig.values)
        np.testing.assert_allclose(got.t, sig.t, atol=1e-9)
    assert back.start_ns == T0_NS and back.meta["time_source"] == "header.stamp"
    again = tmp_path / "again.mcap"
    mcap.write(back.select(["/pad/imu:linear_acceleration.x"]), again, schema="imu")
    np.testing.assert_array_equal(mcap.read(again)["/pad/imu:linear_acceleration.x"].values,
                                  rec["pad_accel"].values)


def test_writer_refuses_what_it_cannot_write(tmp_path):
    irregular = Recording([Signal("x", [1.0, 2.0, 3.0], time=[0.0, 0.1, 0.5])])
    with pytest.raises(GroanlabError, match="not uniformly sampled"):
        mcap.write(irregular, tmp_path / "x.mcap")
    with pytest.raises(GroanlabError, match="no sensor_msgs/Imu field for channel"):
        mcap.write(Recording([Signal("p", [1.0], fs=1.0)]), tmp_path / "y.mcap", schema="imu")
    with pytest.raises(GroanlabError, match="schema must be one of"):
        mcap.write(irregular, tmp_path / "z.mcap", schema="csv")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_time_window_reads_only_overlapping_chunks(tmp_path):
    rec = _uniform_recording(n=50_000)
    path = tmp_path / "long.mcap"
    mcap.write(rec, path, batch_samples=500, chunk_size=16_000)
    full = mcap.read(path)
    part = mcap.read(path, t_from=2.0, t_to=2.5)
    stats, all_stats = part.meta["mcap"], full.meta["mcap"]
    assert stats["indexed"] and all_stats["chunks_decoded"] == all_stats["chunks"] > 20
    assert stats["chunks_decoded"] <= 9  # 5 in the window, 1 margin each side, the first
    assert stats["messages_decoded"] < all_stats["messages_decoded"] / 4
    sig, ref = part["/groanlab/batch:pad_accel"], full["/groanlab/batch:pad_accel"].window(2.0, 2.5)
    np.testing.assert_array_equal(sig.values, ref.values)
    assert sig.t0 == pytest.approx(2.0) and sig.n == 5001 and sig.fs == 10_000.0


def test_a_window_after_the_end_says_so_not_no_numeric_channels(tmp_path):
    path = tmp_path / "short.mcap"
    mcap.write(_uniform_recording(n=1000), path)  # 0.1 s at 10 kHz
    with pytest.raises(GroanlabError, match=r"no samples in the time window 10 s \.\. 20 s "
                                            r"\(the file has channels: /groanlab/batch:"):
        mcap.read(path, t_from=10.0, t_to=20.0)


def test_channel_selection_decodes_only_its_topics(imu_file, tmp_path):
    rec = _uniform_recording(n=1000)
    path = tmp_path / "two.mcap"
    mcap.write(rec, path, schema="imu")
    got = mcap.read(path, channels=["/disc/imu:linear_acceleration.x"])
    assert got.names == ["/disc/imu:linear_acceleration.x"]
    assert got.meta["mcap"]["channels_decoded"] == 1
    with pytest.raises(ChannelError, match=r"no channel '/pad/imu:nope'.*"
                       r"/pad/imu:linear_acceleration.x.*/disc/imu:linear_acceleration.x"):
        mcap.read(path, channels=["/pad/imu:nope"])
    with pytest.raises(ChannelError, match=r"no channel 'pad_accel'.*/pad/imu:orientation.x"):
        mcap.read(path, channels=["pad_accel"])


def test_json_per_sample_nested_and_log_time(tmp_path):
    path = tmp_path / "j.mcap"
    with open(path, "wb") as fh:
        writer = McapWriter(fh)
        writer.start()
        sid = writer.register_schema("rig", "jsonschema", b"{}")
        cid = writer.register_channel("/rig/json", "json", sid)
        for i in range(10):
            data = {"force": {"normal": 100.0 + i, "label": "x"}, "temps": [20.0, 21.0 + i],
                    "ok": True}
            writer.add_message(cid, log_time=T0_NS + i * 10**8, publish_time=0,
                               data=json.dumps(data).encode())
        writer.finish()
    rec = mcap.read(path)
    assert rec.meta["time_source"] == "log_time" and rec.start_ns == T0_NS
    np.testing.assert_array_equal(rec["/rig/json:force.normal"].values, 100.0 + np.arange(10))
    np.testing.assert_array_equal(rec["/rig/json:temps[1]"].values, 21.0 + np.arange(10))
    assert rec["/rig/json:temps[1]"].fs == pytest.approx(10.0)
    assert "/rig/json:force.label" not in rec


def test_protobuf_messages(tmp_path):
    from google.protobuf.wrappers_pb2 import DoubleValue
    from mcap_protobuf.writer import Writer as ProtoWriter

    path = tmp_path / "p.mcap"
    with open(path, "wb") as fh:
        writer = ProtoWriter(fh)
        for i in range(5):
            writer.write_message("/brake/pressure", DoubleValue(value=1e5 * i),
                                 log_time=T0_NS + i * 10**6, publish_time=T0_NS)
        writer.finish()
    rec = mcap.read(path)
    np.testing.assert_array_equal(rec["/brake/pressure:value"].values, 1e5 * np.arange(5))


def test_gaps_and_repeated_times_are_reported_not_interpolated(tmp_path):
    path = tmp_path / "gap.mcap"
    with open(path, "wb") as fh:
        writer = McapWriter(fh)
        writer.start()
        sid = writer.register_schema(mcap_batched.SCHEMA_NAME, "ros2msg",
                                     mcap_batched.SCHEMA_TEXT.encode())
        cid = writer.register_channel("/b", "cdr", sid)
        for t0_ns in (T0_NS, T0_NS + 10**7, T0_NS + 3 * 10**7):  # 10 ms batches, one missing
            block = np.arange(10.0).reshape(1, 10) + t0_ns
            writer.add_message(cid, log_time=t0_ns, publish_time=t0_ns,
                               data=mcap_batched.encode(t0_ns, 1000.0, ["a"], ["m"], block))
        writer.finish()
    with pytest.warns(DataQualityWarning, match="/b:a: SampleBatch messages do not continue"):
        back = mcap.read(path)
    sig = back["/b:a"]
    assert not sig.is_uniform and sig.n == 30
    np.testing.assert_allclose(sig.t[[9, 10, 19, 20]], [0.009, 0.010, 0.019, 0.030])
    path = tmp_path / "dup.mcap"
    with open(path, "wb") as fh:
        writer = McapWriter(fh)
        writer.start()
        cid = writer.register_channel("/j", "json", writer.register_schema("j", "jsonschema",
                                                                           b"{}"))
        for i, t in enumerate([0, 10, 10, 20]):
            writer.add_message(cid, log_time=T0_NS + t, publish_time=0,
                               data=json.dumps({"x": i}).encode())
        writer.finish()
    with pytest.warns(DataQualityWarning, match="1 messages repeat the time"):
        back = mcap.read(path)
    np.testing.assert_array_equal(back["/j:x"].values, [0, 1, 2, 3])
