"""A rosbag2 folder (``metadata.yaml`` + one MCAP file) written with ``rosbags``, streamed.

``rosbags`` keeps the open MCAP chunk (up to 1 MiB) in memory and writes
``metadata.yaml`` when the bag closes. :meth:`BagWriter.flush` closes the chunk early,
flushes the file to the OS and rewrites ``metadata.yaml`` with the counts so far (the
recorder calls it every second), so a crash loses at most the last second: the bag's
data is on disk in complete chunks (schemas and channels in the first), which a streaming
MCAP reader reads as it is and ``mcap recover`` (the MCAP command-line tool) turns into an
indexed file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Literal

from armature._errors import BagError
from armature._extras import require
from armature.ros._messages import typestore

__all__ = ["BagWriter", "latched_qos"]

BAG_VERSION: Literal[9] = 9  # rosbag2 metadata version of Jazzy (its readers take 8 and 9)


def latched_qos() -> list[Any]:
    """Offered QoS of a latched topic (reliable, transient local, depth 1)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    zero = QosTime(0, 0)
    return [
        Qos(
            QosHistory.KEEP_LAST,
            1,
            QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL,
            zero,
            zero,
            QosLiveliness.AUTOMATIC,
            zero,
            False,
        )
    ]


class BagWriter:
    """One bag being written: connections by topic, messages by controller time."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        require("rosbags", "ros", "writing ROS 2 bags")
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.errors import WriterError

        self.path = Path(path)
        self.ts = typestore()
        self._w = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        try:
            self._w.open()
        except WriterError as exc:
            raise BagError(str(self.path), f"cannot write the bag: {exc}") from None
        self.conns: dict[str, Any] = {}
        self.bytes = 0
        self.closed = False

    def connection(self, topic: str, msgtype: str, *, latched: bool = False) -> Any:
        """The topic's connection (added on first use)."""
        c = self.conns.get(topic)
        if c is None:
            qos = latched_qos() if latched else []
            c = self._w.add_connection(topic, msgtype, typestore=self.ts, offered_qos_profiles=qos)
            self.conns[topic] = c
        return c

    def write(
        self, topic: str, msgtype: str, ns: int, data: bytes, *, latched: bool = False
    ) -> None:
        """One serialised message at log time ``ns`` [ns of controller time]."""
        self._w.write(self.connection(topic, msgtype, latched=latched), int(ns), data)
        self.bytes += len(data)

    def flush(self) -> None:
        """Put everything written so far on disk (and a ``metadata.yaml`` that says so)."""
        st = getattr(self._w, "storage", None)
        if st is None:
            return
        chunk = getattr(st, "chunk", None)
        if chunk is not None and chunk.bio.tell() and hasattr(st, "close_chunk"):
            st.close_chunk()
        bio = getattr(st, "bio", None)
        if bio is not None:
            bio.flush()
        self._provisional_metadata()

    def _provisional_metadata(self) -> None:
        from io import StringIO

        from rosbags.rosbag2.metadata import dump_qos_v9
        from ruamel.yaml import YAML

        w = self._w
        start = w.min_timestamp if sum(w.counts.values()) else 0
        info = {
            "version": BAG_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [f"{self.path.name}.mcap"],
            "duration": {"nanoseconds": max(0, w.max_timestamp - start)},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(w.counts.values()),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": c.topic,
                        "type": c.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": dump_qos_v9(c.ext.offered_qos_profiles),  # type: ignore[union-attr]
                        "type_description_hash": c.digest,
                    },
                    "message_count": w.counts[c.id],
                }
                for c in w.connections
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [],
            "custom_data": None,
            "ros_distro": "rosbags",
        }
        yaml = YAML(typ="safe")
        yaml.default_flow_style = False
        buf = StringIO()
        yaml.dump({"rosbag2_bagfile_information": info}, buf)
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(buf.getvalue(), "utf8")
        tmp.replace(self.path / "metadata.yaml")

    def close(self) -> None:
        """Write the MCAP summary and the final ``metadata.yaml``."""
        if not self.closed:
            self.closed = True
            self._w.close()
