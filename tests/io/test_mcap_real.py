"""Every file in shared/datasets/real-mcap/: read (checked against the mcap library) or refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import groanlab.io as groanlab_io
from groanlab.errors import FormatError
from groanlab.io import mcap


@pytest.fixture(scope="module")
def real_mcap() -> Path:
    """The real MCAP files (shared/ sits beside the repository clone)."""
    folder = Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / "real-mcap"
    if not folder.is_dir():
        pytest.skip(f"{folder} not present")
    return folder


def _library_messages(path: Path) -> dict[str, list]:
    """topic -> decoded messages, by the mcap library and mcap_ros2 (the independent route)."""
    out: dict[str, list] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append(msg)
    return out


def test_talker_rosout_numbers_and_stamps(real_mcap):
    path = real_mcap / "rosbag2__rosbag2_py_test_resources_mcap_talker_talker.mcap"
    rec = mcap.read(path)
    logs = _library_messages(path)["/rosout"]
    assert rec.names == ["/rosout:level", "/rosout:line"]  # /topic is std_msgs/String only
    np.testing.assert_array_equal(rec["/rosout:level"].values, [m.level for m in logs])
    np.testing.assert_array_equal(rec["/rosout:line"].values, [m.line for m in logs])
    stamps = [m.stamp.sec * 10**9 + m.stamp.nanosec for m in logs]
    assert rec.start_ns == min(stamps)
    assert rec.meta["time_source"] == "stamp"  # rcl_interfaces/Log has its own stamp field
    np.testing.assert_allclose(rec["/rosout:level"].t, (np.array(stamps) - min(stamps)) * 1e-9)


@pytest.mark.parametrize(("name", "topic_counts"), [
    ("rosbag2__rosbag2_tests_resources_mcap_cdr_test_cdr_test_0.mcap",
     {"/test_topic": 3, "/array_topic": 4}),
    ("rosbag2__rosbag2_transport_test_resources_mcap_test_bag_for_seek_test_bag_for_seek_0.mcap",
     {"topic1": 5}),
])
def test_basic_types_and_arrays(real_mcap, name, topic_counts):
    path = real_mcap / name
    rec = mcap.read(path)
    messages = _library_messages(path)
    assert {t: len(m) for t, m in messages.items()} == topic_counts
    for topic, msgs in messages.items():
        for field in ("int32_value", "float64_value", "uint64_value"):
            if hasattr(msgs[0], field):
                np.testing.assert_array_equal(rec[f"{topic}:{field}"].values,
                                              [getattr(m, field) for m in msgs])
        if hasattr(msgs[0], "float64_values"):
            for k in range(len(msgs[0].float64_values)):
                np.testing.assert_array_equal(rec[f"{topic}:float64_values[{k}]"].values,
                                              [m.float64_values[k] for m in msgs])
    for sig in rec:
        assert sig.n == topic_counts[sig.name.rpartition(":")[0]]
    assert rec.meta["time_source"] == "log_time"


@pytest.mark.parametrize(("name", "message"), [
    ("keelson__klog_2024-05-15.mcap",
     r"not an MCAP file \(bad magic b'\\x89MCAP0\\n\\x01', expected"),
    ("keelson__test.mcap", r"no numeric channels \(keelson.primitives.TimestampedBytes on "
                           r"rise/v0/.*and 646 more\)"),
    ("plotjuggler__data_tamer_test_sample_0_7.mcap",
     r"no readable channel: topic channelA: unsupported message encoding 'data_tamer'"),
    ("rosbag2__rosbag2_py_test_resources_mcap_wbag_wbag_0.mcap",
     r"no numeric channels \(std_msgs/msg/String on AAA, BBB, CCC, and 5 more\)"),
    ("rosbag2__rosbag2_tests_resources_mcap_bag_with_topics_and_service_events_bag_with_topics_"
     "and_service_events.mcap",
     r"no readable channel: topic /test_service2/_service_event: cannot parse its ros2msg "
     r"schema 'test_msgs/srv/BasicTypes_Event'"),
    ("rosbag2__rosbag2_tests_resources_mcap_wrong_rmw_test_wrong_rmw_test_0.mcap",
     r"no readable channel: topic /test_topic: unsupported message encoding 'wrong_format'"),
])
def test_unreadable_files_are_refused_in_one_line(real_mcap, name, message):
    with pytest.raises(FormatError, match=message) as info:
        groanlab_io.read(real_mcap / name)  # through format detection, as the CLI does
    assert "\n" not in str(info.value) and name in str(info.value)


def test_every_real_file_is_covered(real_mcap):
    covered = {"rosbag2__rosbag2_py_test_resources_mcap_talker_talker.mcap",
               "rosbag2__rosbag2_tests_resources_mcap_cdr_test_cdr_test_0.mcap",
               "rosbag2__rosbag2_transport_test_resources_mcap_test_bag_for_seek_test_bag_for_"
               "seek_0.mcap", "keelson__klog_2024-05-15.mcap", "keelson__test.mcap",
               "plotjuggler__data_tamer_test_sample_0_7.mcap",
               "rosbag2__rosbag2_py_test_resources_mcap_wbag_wbag_0.mcap",
               "rosbag2__rosbag2_tests_resources_mcap_bag_with_topics_and_service_events_bag_"
               "with_topics_and_service_events.mcap",
               "rosbag2__rosbag2_tests_resources_mcap_wrong_rmw_test_wrong_rmw_test_0.mcap"}
    assert {p.name for p in real_mcap.glob("*.mcap")} == covered
