"""Recording ROS 2 messages to MCAP (the `mcap` library), as rosbag2 writes them: CDR payloads, ``ros2msg``
schemas. Foxglove Studio opens the files, and ``ros2 bag info`` on a ROS install reads them.

A schema is the message's .msg text followed by every type it uses, each after a line of 80 '=' and
``MSG: <package>/<Type>``: the concatenated definition rosbag2 stores, built here from the installed .msg
files of each package.
"""

from __future__ import annotations

import re
import struct
import threading
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from mcap.writer import CompressionType, Writer

SEPARATOR = "=" * 80
PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}  # fmt: skip


def _msg_text(package: str, name: str) -> str:
    path = Path(get_package_share_directory(package)) / "msg" / f"{name}.msg"
    return path.read_text(encoding="utf-8")


def _dependencies(package: str, text: str) -> list[tuple[str, str]]:
    """The non-primitive field types of a .msg text, as (package, Type)."""
    found = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        field_type = re.sub(r"\[[^\]]*\]$", "", line.split()[0]).split("<=")[0]
        if field_type in PRIMITIVES:
            continue
        parts = field_type.split("/")
        found.append((parts[0], parts[-1]) if len(parts) > 1 else (package, field_type))
    return found


def message_definition(datatype: str) -> str:
    """The concatenated definition of ``<package>/msg/<Type>`` (e.g. sensor_msgs/msg/JointState)."""
    package, _, name = datatype.split("/")
    text = _msg_text(package, name)
    parts, seen = [text.rstrip("\n")], set()
    pending = _dependencies(package, text)
    while pending:
        dependency = pending.pop(0)
        if dependency in seen:
            continue
        seen.add(dependency)
        dependency_text = _msg_text(*dependency)
        parts.append(f"{SEPARATOR}\nMSG: {dependency[0]}/{dependency[1]}\n{dependency_text.rstrip(chr(10))}")
        pending += _dependencies(dependency[0], dependency_text)
    return "\n".join(parts) + "\n"


def cdr_leading_stamp(data: bytes) -> int:
    """The builtin_interfaces/Time (ns) a CDR-serialized message opens with: its std_msgs/Header's stamp, or
    a rosgraph_msgs/Clock's clock. Little-endian CDR (what Fast DDS writes on x86 and ARM) is read as is; a
    big-endian one is byte-swapped."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(
            f"not a CDR message with a leading time stamp ({len(data)} bytes, header {data[:4]!r})"
        )
    sec, nanosec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nanosec


class McapRecorder:
    """Thread-safe: ``add(topic, datatype, cdr_bytes, time_ns)`` from any callback; ``close()`` at the end."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self._file = open(self.path, "wb")  # noqa: SIM115 - kept open for the recording
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="wrist_bringup demo")
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._sequence = 0
        self._lock = threading.Lock()
        self.counts: dict[str, int] = {}

    def add(self, topic: str, datatype: str, data: bytes, time_ns: int) -> None:
        with self._lock:
            if self._writer is None:
                return
            channel = self._channels.get(topic)
            if channel is None:
                schema = self._schemas.get(datatype)
                if schema is None:
                    schema = self._writer.register_schema(
                        name=datatype, encoding="ros2msg", data=message_definition(datatype).encode()
                    )
                    self._schemas[datatype] = schema
                channel = self._writer.register_channel(topic=topic, message_encoding="cdr", schema_id=schema)
                self._channels[topic] = channel
            self._sequence += 1
            self._writer.add_message(channel, log_time=time_ns, data=data, publish_time=time_ns,
                                     sequence=self._sequence)  # fmt: skip
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        with self._lock:
            if self._writer is not None:
                self._writer.finish()
                self._file.close()
                self._writer = None
