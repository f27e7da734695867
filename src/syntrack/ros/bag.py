"""rosbag2 bags as syntrack writes and reads them, with `rosbags` (pure Python, no rclpy): MCAP
storage, rosbag2 format version 9, the message definitions of ROS 2 Kilted (rosbags' own type
store), topics stored by their fully qualified names (`/odom`, as `ros2 bag record` stores
them), each message's timestamp the time it was received [ns].

A bag folder holds `metadata.yaml` and `<folder name>.mcap`. Topic names given without the
leading `/` (interface.TOPICS) match the stored ones (`fully_qualified`).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from syntrack.errors import UserError

BAG_VERSION = 9  # rosbag2's metadata format version rosbags writes


def typestore():
    """rosbags' type store of ROS 2 Kilted (the distribution the ros extra installs)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_KILTED)


def fully_qualified(topic: str) -> str:
    """A topic name with its leading `/` (`odom` -> `/odom`; `/clock` stays)."""
    return topic if topic.startswith("/") else "/" + topic


class BagWriter:
    """An MCAP bag being written at `path` (a folder that must not exist yet): connections
    added per topic (`connection`), raw CDR messages written (`write`); `close` writes the
    metadata, `abort` leaves an unusable bag. Use as a context manager (closed on success,
    aborted on an exception)."""

    def __init__(self, path: Path, topic_types: dict[str, str]):
        from rosbags.rosbag2 import StoragePlugin, Writer

        store = typestore()
        self.writer = Writer(Path(path), version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections = {fully_qualified(t): self.writer.add_connection(
            fully_qualified(t), msgtype, typestore=store) for t, msgtype in topic_types.items()}
        self.counts = dict.fromkeys(self.connections, 0)

    def write(self, topic: str, received_ns: int, cdr: bytes) -> None:
        """One message of `topic` (as given to the constructor, or fully qualified): its CDR
        bytes (with the encapsulation header, as rclpy serialises them) received at
        received_ns [ns]."""
        name = fully_qualified(topic)
        self.writer.write(self.connections[name], received_ns, cdr)
        self.counts[name] += 1

    def close(self) -> None:
        self.writer.close()

    def abort(self) -> None:
        self.writer.abort()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False


def read_topics(path: Path, topics: Iterable[str]) -> dict[str, list[tuple[int, object]]]:
    """The messages of each of `topics` in the bag at `path`, deserialised (rosbags' message
    classes, fields as in ROS 2), in the bag's order: {topic as given: [(received_ns, msg)]};
    a topic the bag does not hold maps to []. A path that is not a readable bag: UserError."""
    from rosbags.rosbag2 import Reader

    wanted = {fully_qualified(t): t for t in topics}
    found: dict[str, list[tuple[int, object]]] = {t: [] for t in wanted.values()}
    store = typestore()
    try:
        with Reader(Path(path)) as reader:
            connections = [c for c in reader.connections if fully_qualified(c.topic) in wanted]
            for connection, received_ns, raw in reader.messages(connections=connections):
                message = store.deserialize_cdr(raw, connection.msgtype)
                found[wanted[fully_qualified(connection.topic)]].append((received_ns, message))
    except UserError:
        raise
    except Exception as exc:  # rosbags raises its own errors, and OSError, for a bad bag
        raise UserError(f"{path}: not a readable rosbag2 bag: "
                        f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                        ) from None
    return found
