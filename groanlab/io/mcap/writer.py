"""Writing Recordings as MCAP: groanlab's SampleBatch (CDR or JSON), ROS 2 ``sensor_msgs/msg/Imu``.

The files are written with the mcap library's writer (chunked, zstd, with summary and
indexes) to a temporary file that is renamed into place (:mod:`groanlab._util.atomic`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping

import numpy as np

from groanlab._util.atomic import atomic_open
from groanlab.errors import GroanlabError
from groanlab.io.mcap import batched, cdr
from groanlab.recording import Recording, Signal

IMU_SCHEMA_TEXT = """\
std_msgs/Header header
geometry_msgs/Quaternion orientation
float64[9] orientation_covariance
geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance
geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""

IMU_TYPE = "sensor_msgs/msg/Imu"
IMU_FIELDS = cdr.STAMPED_FIELDS[IMU_TYPE]

SCHEMAS = ("batched", "json-batched", "imu")


def _open_writer(fh, compression: str, chunk_size: int):
    from mcap.writer import CompressionType, Writer

    kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
             "none": CompressionType.NONE}
    if compression not in kinds:
        raise GroanlabError(f"MCAP compression must be one of {', '.join(kinds)}, "
                            f"got {compression!r}")
    writer = Writer(fh, chunk_size=chunk_size, compression=kinds[compression])
    writer.start(profile="ros2", library="groanlab")
    return writer


def _time_groups(rec: Recording) -> list[list[Signal]]:
    """Uniform channels grouped by identical time base (rate, start, length)."""
    groups: dict[tuple[float, float, int], list[Signal]] = {}
    for sig in rec:
        if not sig.is_uniform:
            raise GroanlabError(f"channel {sig.name!r} is not uniformly sampled; the batched "
                                "MCAP schema needs a sample rate (resample it first)")
        groups.setdefault((sig.fs, sig.t0, sig.n), []).append(sig)
    return list(groups.values())


def write_batched(rec: Recording, path: str | os.PathLike, *, encoding: str,
                  topic: str, batch_samples: int, compression: str, chunk_size: int) -> None:
    """Write ``rec`` as SampleBatch messages (``encoding`` ``"cdr"`` or ``"json"``)."""
    if batch_samples < 1:
        raise GroanlabError(f"batch_samples must be >= 1, got {batch_samples}")
    start_ns = int(rec.start_ns or 0)
    groups = _time_groups(rec)
    with atomic_open(path, "wb") as fh:
        writer = _open_writer(fh, compression, chunk_size)
        schema_id = writer.register_schema(
            name=batched.SCHEMA_NAME,
            encoding="ros2msg" if encoding == "cdr" else "jsonschema",
            data=(batched.SCHEMA_TEXT.encode() if encoding == "cdr"
                  else json.dumps(_JSON_SCHEMA).encode()))
        for k, group in enumerate(groups):
            name = topic if len(groups) == 1 else f"{topic}{k}"
            roles = {s.name: s.role for s in group if s.role}
            cid = writer.register_channel(topic=name, message_encoding=encoding,
                                          schema_id=schema_id,
                                          metadata=batched.roles_metadata(roles))
            _write_group(writer, cid, group, start_ns, batch_samples, encoding)
        writer.finish()


_JSON_SCHEMA = {
    "title": batched.SCHEMA_NAME, "type": "object",
    "properties": {"t0_ns": {"type": "integer"}, "sample_rate": {"type": "number"},
                   "names": {"type": "array", "items": {"type": "string"}},
                   "units": {"type": "array", "items": {"type": "string"}},
                   "data": {"type": "array", "items": {"type": "array",
                                                         "items": {"type": "number"}}}},
}


def _write_group(writer, cid: int, group: list[Signal], start_ns: int, batch_samples: int,
                 encoding: str) -> None:
    fs, t0 = group[0].fs, group[0].t0
    names = [s.name for s in group]
    units = [s.unit for s in group]
    block = np.vstack([s.values for s in group])
    for seq, lo in enumerate(range(0, block.shape[1], batch_samples)):
        t0_ns = start_ns + round((t0 + lo / fs) * 1e9)
        part = block[:, lo:lo + batch_samples]
        if encoding == "cdr":
            data = batched.encode(t0_ns, fs, names, units, part)
        else:
            data = json.dumps({"t0_ns": t0_ns, "sample_rate": fs, "names": names,
                               "units": units, "data": part.tolist()}).encode()
        writer.add_message(channel_id=cid, log_time=t0_ns, publish_time=t0_ns, data=data,
                           sequence=seq)


# ===================================================================== Imu
def imu_targets(rec: Recording, fields: Mapping[str, str] | None) -> dict[str, dict[str, Signal]]:
    """Imu topic -> {Imu field -> Signal} for the channels of ``rec``.

    A channel goes to ``fields[name]`` or ``fields[role]`` (``"topic:field"``), else, if
    its name already is ``topic:<Imu field>``, to that, else by role: ``pad_accel`` ->
    ``/pad/imu:linear_acceleration.x``, ``disc_accel`` -> ``/disc/imu:linear_acceleration.x``.
    """
    fields = dict(fields or {})
    targets: dict[str, dict[str, Signal]] = {}
    unmapped = []
    for sig in rec:
        target = fields.get(sig.name) or (fields.get(sig.role) if sig.role else None)
        if target is None and sig.name.rpartition(":")[2] in IMU_FIELDS:
            target = sig.name
        if target is None and sig.role in ("pad_accel", "disc_accel"):
            target = f"/{sig.role.split('_')[0]}/imu:linear_acceleration.x"
        if target is None:
            unmapped.append(sig.name)
            continue
        topic, _, field = target.rpartition(":")
        if field not in IMU_FIELDS or not topic:
            raise GroanlabError(f"channel {sig.name!r}: {target!r} is not 'topic:<Imu field>' "
                                f"(fields: {', '.join(IMU_FIELDS)})")
        targets.setdefault(topic, {})[field] = sig
    if unmapped:
        raise GroanlabError(f"no sensor_msgs/Imu field for channel(s) {', '.join(unmapped)}; "
                            "map them with imu_fields={'name': '/topic:linear_acceleration.x'}")
    return targets


def imu_payloads(t_ns: np.ndarray, fields: Mapping[str, np.ndarray], frame_id: str) -> np.ndarray:
    """CDR (little endian) Imu payloads, one row per sample (all rows the same length).

    Fields not given are 0, except ``orientation.w`` = 1 and
    ``orientation_covariance[0]`` = -1 (REP 145: no orientation estimate).
    """
    frame = frame_id.encode("utf-8") + b"\x00"
    pos = (12 + len(frame) + 7) // 8 * 8
    n = t_ns.size
    rows = np.zeros((n, 4 + pos + 8 * len(IMU_FIELDS)), dtype=np.uint8)
    rows[:, 1] = 1  # CDR_LE encapsulation
    sec, nanosec = np.divmod(t_ns, 1_000_000_000)
    rows[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
    rows[:, 8:12] = nanosec.astype("<u4").view(np.uint8).reshape(n, 4)
    rows[:, 12:16] = np.frombuffer(np.array(len(frame), "<u4").tobytes(), np.uint8)
    rows[:, 16:16 + len(frame)] = np.frombuffer(frame, np.uint8)
    block = np.zeros((n, len(IMU_FIELDS)), dtype="<f8")
    block[:, IMU_FIELDS.index("orientation.w")] = 1.0
    block[:, IMU_FIELDS.index("orientation_covariance[0]")] = -1.0
    for field, values in fields.items():
        block[:, IMU_FIELDS.index(field)] = values
    rows[:, 4 + pos:] = block.view(np.uint8).reshape(n, -1)
    return rows


def write_imu(rec: Recording, path: str | os.PathLike, *, imu_fields: Mapping[str, str] | None,
              frame_id: str, compression: str, chunk_size: int) -> None:
    """Write ``rec`` as per-sample ROS 2 ``sensor_msgs/msg/Imu`` messages (stamp = log time)."""
    start_ns = int(rec.start_ns or 0)
    targets = imu_targets(rec, imu_fields)
    with atomic_open(path, "wb") as fh:
        writer = _open_writer(fh, compression, chunk_size)
        schema_id = writer.register_schema(name=IMU_TYPE, encoding="ros2msg",
                                           data=IMU_SCHEMA_TEXT.encode())
        for topic, sigs in targets.items():
            first = next(iter(sigs.values()))
            for sig in sigs.values():
                if sig.n != first.n or not np.allclose(sig.t, first.t, rtol=0, atol=1e-9):
                    raise GroanlabError(f"Imu topic {topic}: channels {first.name!r} and "
                                        f"{sig.name!r} are not sampled at the same times")
            t_ns = start_ns + np.round(first.t * 1e9).astype(np.int64)
            rows = imu_payloads(t_ns, {f: s.values for f, s in sigs.items()}, frame_id)
            cid = writer.register_channel(topic=topic, message_encoding="cdr",
                                          schema_id=schema_id)
            for seq, (stamp, row) in enumerate(zip(t_ns.tolist(), rows, strict=True)):
                writer.add_message(channel_id=cid, log_time=stamp, publish_time=stamp,
                                   data=row.tobytes(), sequence=seq)
        writer.finish()
