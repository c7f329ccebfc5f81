"""MCAP recordings: ROS 2 CDR, protobuf and JSON messages; groanlab's batched schema.

Channels are named ``topic:field.path`` (``/pad/imu:linear_acceleration.x``,
``/rig/array:data[3]``, ``/rig/batch:pad_accel`` for a SampleBatch channel).

Reading (:func:`read`) is done in submodules: the container and recovery in
:mod:`~groanlab.io.mcap.records`, ROS 2 fast decoders in :mod:`~groanlab.io.mcap.cdr`,
the batched schema in :mod:`~groanlab.io.mcap.batched`, the general decoders in
:mod:`~groanlab.io.mcap.decode`, Signals in :mod:`~groanlab.io.mcap.assemble`.

Units: ``sensor_msgs/msg/Imu`` linear_acceleration is m/s^2, angular_velocity rad/s,
orientation (a unit quaternion) ``1``; a SampleBatch carries its units (converted to
SI); every other field's unit is unknown and given as ``""``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

from groanlab.errors import GroanlabError
from groanlab.io.mcap import writer
from groanlab.io.mcap.reader import read_mcap
from groanlab.io.mcap.records import MAGIC
from groanlab.recording import Recording

NAME = "mcap"
SUFFIXES = (".mcap",)


def sniff(head: bytes) -> bool:
    """True if ``head`` (the first bytes of a file) starts like the MCAP magic.

    Only the first 5 bytes (``\x89MCAP``) are required, so that a file whose magic was
    damaged (e.g. line endings rewritten) reaches :func:`read`, which says so.
    """
    return head.startswith(MAGIC[:5])


def read(path: str | os.PathLike, *, channels: Sequence[str] | None = None,
         t_from: float | None = None, t_to: float | None = None,
         strict: bool = False) -> Recording:
    """Read an MCAP file.

    Parameters
    ----------
    path : path-like
        The ``.mcap`` file (opened read-only, memory-mapped).
    channels : sequence of str, optional
        ``topic:field.path`` names to keep; only their topics are decoded.
    t_from, t_to : float, optional
        Time window (s from the earliest sample); only chunks whose log times overlap
        it (plus one chunk each side and the first) are decompressed.
    strict : bool
        Raise :class:`~groanlab.errors.FormatError` instead of recovering a truncated
        file, a damaged chunk or messages that do not match their schema.

    Returns
    -------
    Recording
        ``meta``: ``start_ns`` (epoch ns of the earliest sample), ``time_source``
        (``"header.stamp"``, ``"log_time"``, ``"t0_ns"`` or ``"mixed: ..."``),
        ``warnings`` and ``mcap`` (``indexed``, ``chunks``, ``chunks_decoded``,
        ``messages_decoded``).
    """
    return read_mcap(path, channels=None if channels is None else list(channels),
                     t_from=t_from, t_to=t_to, strict=strict)


def write(rec: Recording, path: str | os.PathLike, *, schema: str = "batched",
          topic: str = "/groanlab/batch", batch_samples: int = 1000,
          imu_fields: Mapping[str, str] | None = None, frame_id: str = "groanlab",
          compression: str = "zstd", chunk_size: int = 1 << 20) -> None:
    """Write ``rec`` as MCAP, atomically.

    Parameters
    ----------
    rec : Recording
        Channels to write (uniformly sampled for the batched schemas).
    path : path-like
        Output file.
    schema : {"batched", "json-batched", "imu"}
        ``groanlab_msgs/msg/SampleBatch`` in CDR or JSON (channels read back as
        ``topic:<channel name>``), or one ROS 2 ``sensor_msgs/msg/Imu`` per sample.
    topic : str
        Topic of the batched messages (a suffix 0, 1 ... per group of channels that
        do not share one time base).
    batch_samples : int
        Samples per channel in one SampleBatch message.
    imu_fields : mapping, optional
        Channel name or role -> ``"topic:Imu field"``; see :func:`writer.imu_targets`.
    frame_id : str
        ``header.frame_id`` of the Imu messages.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    chunk_size : int
        Target uncompressed chunk size (bytes).
    """
    if schema not in writer.SCHEMAS:
        raise GroanlabError(f"MCAP schema must be one of {', '.join(writer.SCHEMAS)}, "
                            f"got {schema!r}")
    if schema == "imu":
        writer.write_imu(rec, path, imu_fields=imu_fields, frame_id=frame_id,
                             compression=compression, chunk_size=chunk_size)
        return
    writer.write_batched(rec, path, encoding="cdr" if schema == "batched" else "json",
                             topic=topic, batch_samples=batch_samples,
                             compression=compression, chunk_size=chunk_size)
