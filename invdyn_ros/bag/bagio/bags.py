# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Bag files in and out, without ROS: rosbag2 (MCAP, sqlite3), ROS 1 and cut-short MCAP files.

Times are integer nanoseconds: the bag's log (receive) time of each message. Messages are handed
out as the bytes stored in the bag; `BagReader.cdr` turns them into ROS 2 CDR for publishing.
"""
from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
import shutil
import tempfile
from typing import Callable, Iterable, Iterator, Optional, Sequence

from invdyn_ros.errors import BagError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.convert.converter import generate_message_converter
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import get_types_from_idl, get_types_from_msg, get_typestore, Stores
import yaml

_INFINITE = QosTime(2147483647, 4294967295)
LATCHED_QOS = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
                  _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False)
VOLATILE_QOS = LATCHED_QOS._replace(depth=100, durability=QosDurability.VOLATILE)


def ros2_typestore():
    """Return the typestore of ROS 2 Jazzy's standard messages (shared, do not register into)."""
    global _JAZZY
    if _JAZZY is None:
        _JAZZY = get_typestore(Stores.ROS2_JAZZY)
    return _JAZZY


_JAZZY = None


@dataclass(frozen=True)
class TopicMeta:
    """What a bag says about one topic: type, message count, and whether it was latched."""

    name: str
    msgtype: str
    count: int
    latched: bool


class BagReader:
    """
    One bag opened for reading; a context manager.

    Accepts a rosbag2 directory (MCAP or sqlite3 storage), a ROS 1 `.bag` file, or an `.mcap` file
    or directory whose recording was cut short (no footer or no metadata.yaml). What could not be
    read is kept in `problem` (None for a sound bag) instead of being raised, so that callers can
    still report on the messages before the damage.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        """Open the bag at `path`; raise BagError naming the path when nothing can be read."""
        self.path = Path(path)
        self.problem: Optional[str] = None
        self.kind = ''
        self._any: Optional[AnyReader] = None
        self._stream: Optional[list[tuple[str, int, bytes]]] = None
        self._files: Sequence[Path] = ()
        self._span = (0, 0)  # log times [ns] of the first and last message read record by record
        self._converters: dict[str, Callable] = {}
        if not self.path.exists():
            raise BagError(f'bag {self.path}: no such file or directory')
        self.typestore = ros2_typestore()
        self.topics: dict[str, TopicMeta] = {}
        target = self._rosbag_target()
        if target is not None:
            try:
                self._open_any(target)
                return
            except (AnyReaderError, OSError, ValueError, KeyError, TypeError) as err:
                mcaps = self._mcap_files()
                if not mcaps:
                    raise BagError(f'bag {self.path}: cannot be read as a bag: {err}') from None
                reason = f'{err}'
        else:
            mcaps = self._mcap_files()
            if not mcaps:
                raise BagError(f'bag {self.path}: neither a rosbag2 directory (metadata.yaml), '
                               'a ROS 1 .bag file nor an .mcap file')
            reason = 'no metadata.yaml (recording not closed?)'
        self._open_stream(mcaps, reason)

    # -- opening -------------------------------------------------------------------------------
    def _rosbag_target(self) -> Optional[Path]:
        if self.path.is_file() and self.path.suffix == '.bag':
            return self.path
        if self.path.is_dir() and (self.path / 'metadata.yaml').is_file():
            return self.path
        if self.path.is_file() and self.path.suffix == '.db3' and (
                self.path.parent / 'metadata.yaml').is_file():
            return self.path.parent
        return None

    def _mcap_files(self) -> list[Path]:
        if self.path.is_file():
            return [self.path] if self.path.suffix == '.mcap' else []
        return sorted(self.path.glob('*.mcap'))

    def _open_any(self, target: Path) -> None:
        reader = AnyReader([target], default_typestore=self.typestore)
        reader.open()
        self._any = reader
        self.kind = 'rosbag2' if reader.is2 else 'rosbag1'
        for name, info in reader.topics.items():
            msgtype = info.msgtype or info.connections[0].msgtype
            known = [_is_latched(c.ext) for c in info.connections]
            known = [k for k in known if k is not None]
            self.topics[name] = TopicMeta(name, msgtype, info.msgcount,
                                          _latched(name, msgtype, any(known) if known else None))
        self.typestore = reader.typestore

    def _open_stream(self, files: Sequence[Path], reason: str) -> None:
        """
        Read MCAP records one after the other: the way to read a file without its index.

        This pass keeps only the schemas, channels and counts; `messages` reads the files again
        as it goes, so memory does not grow with the bag. Files whose messages are not in log
        time order (not how rosbag2 writes) are held and sorted instead.
        """
        self.kind = 'mcap'
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        latched: dict[str, Optional[bool]] = {}
        counts: dict[str, int] = {}
        typs: dict = {}
        problems = []
        first, last, ordered = None, None, True
        for file in files:
            try:
                with file.open('rb') as stream:
                    for record in StreamReader(stream, record_size_limit=1 << 30).records:
                        if isinstance(record, Schema):
                            schemas[record.id] = record
                            typs.update(_schema_types(record))
                        elif isinstance(record, Channel):
                            channels[record.id] = record
                            latched[record.topic] = _mcap_latched(record)
                        elif isinstance(record, Message) and record.channel_id in channels:
                            topic = channels[record.channel_id].topic
                            counts[topic] = counts.get(topic, 0) + 1
                            ordered = ordered and (last is None or record.log_time >= last)
                            first = record.log_time if first is None else first
                            last = record.log_time
            except Exception as err:  # noqa: B902 - a damaged file fails in many ways
                problems.append(f'{file.name}: stopped after {sum(counts.values())} messages '
                                f'({type(err).__name__}: {err or "end of file"})')
        if not channels:
            raise BagError(f'bag {self.path}: no readable MCAP channel ({reason}; '
                           + '; '.join(problems) + ')')
        self._files, self._channels = files, channels
        if not ordered:
            self._stream = sorted(self._records(), key=lambda item: item[1])
        self._span = (min(t for _, t, _ in self._stream), max(t for _, t, _ in self._stream)) \
            if self._stream else (first or 0, last or 0)
        if typs:
            store = get_typestore(Stores.EMPTY)
            store.register({**self.typestore.fielddefs, **typs})
            self.typestore = store
        for chan in channels.values():
            schema = schemas.get(chan.schema_id)
            msgtype = schema.name if schema is not None else ''
            self.topics[chan.topic] = TopicMeta(chan.topic, msgtype, counts.get(chan.topic, 0),
                                                _latched(chan.topic, msgtype,
                                                         latched.get(chan.topic)))
        if problems:
            self.problem = f'{reason}; ' + '; '.join(problems)

    def _records(self) -> Iterator[tuple[str, int, bytes]]:
        """Yield the readable messages of the unindexed files, in file order, to the damage."""
        for file in self._files:
            try:
                with file.open('rb') as stream:
                    for record in StreamReader(stream, record_size_limit=1 << 30).records:
                        if isinstance(record, Message) and record.channel_id in self._channels:
                            yield (self._channels[record.channel_id].topic, record.log_time,
                                   record.data)
            except Exception:  # noqa: B902 - recorded in `problem` when the bag was opened
                continue

    # -- reading -------------------------------------------------------------------------------
    @property
    def start_ns(self) -> int:
        """Log time of the first message [ns]; 0 for an empty bag."""
        if self._any is not None:
            return self._any.start_time if self._any.message_count else 0
        return self._span[0]

    @property
    def end_ns(self) -> int:
        """Log time of the last message [ns]; 0 for an empty bag."""
        if self._any is not None:
            return self._any.end_time if self._any.message_count else 0
        return self._span[1]

    @property
    def message_count(self) -> int:
        """Messages the bag holds (as its index says; a cut-short file: those readable)."""
        return sum(t.count for t in self.topics.values())

    def messages(self, topics: Optional[Iterable[str]] = None,
                 start_ns: Optional[int] = None) -> Iterator[tuple[str, int, bytes]]:
        """
        Yield (topic, log time [ns], stored bytes) in log-time order.

        A read error part-way sets `problem` and ends the iteration instead of raising.
        """
        wanted = None if topics is None else set(topics)
        if self._any is None:
            for topic, stamp, raw in (self._stream if self._stream is not None
                                      else self._records()):
                if (wanted is None or topic in wanted) and (start_ns is None or stamp >= start_ns):
                    yield topic, stamp, raw
            return
        conns = [c for c in self._any.connections if wanted is None or c.topic in wanted]
        if not conns:
            return
        count = 0
        try:
            for conn, stamp, raw in self._any.messages(connections=conns, start=start_ns):
                count += 1
                yield conn.topic, stamp, raw
        except Exception as err:  # noqa: B902 - sqlite3/ROS 1 damage shows as many types
            self.problem = (f'read error after {count} messages: {type(err).__name__}: {err}')

    def deserialize(self, raw: bytes, topic: str) -> object:
        """Decode one stored message of `topic`; raise BagError naming the topic if it cannot."""
        msgtype = self.topics[topic].msgtype
        try:
            if self.kind == 'rosbag1':
                return self.typestore.deserialize_ros1(raw, msgtype)
            return self.typestore.deserialize_cdr(raw, msgtype)
        except Exception as err:  # noqa: B902 - garbage bytes fail in many ways
            raise BagError(f'bag {self.path}: a {msgtype} message on {topic} cannot be decoded '
                           f'({type(err).__name__}: {err})') from None

    def cdr(self, raw: bytes, topic: str) -> bytes:
        """Return the message as ROS 2 (Jazzy) CDR bytes, converting a ROS 1 message."""
        if self.kind != 'rosbag1':
            return bytes(raw)
        msgtype = self.topics[topic].msgtype
        conv = self._converters.get(msgtype)
        if conv is None:
            conv = generate_message_converter(self.typestore, ros2_typestore(), msgtype, msgtype,
                                              {}, src_is2=False, dst_is2=True)
            self._converters[msgtype] = conv
        return bytes(conv(raw))

    def close(self) -> None:
        """Release the files."""
        if self._any is not None:
            self._any.close()
            self._any = None

    def __enter__(self) -> 'BagReader':
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Close the bag."""
        self.close()

    def describe(self) -> str:
        """One line: path, kind, topics with counts."""
        topics = ', '.join(f'{t.name} ({t.count})' for t in self.topics.values())
        return f'{self.path} [{self.kind}]: {topics or "no topics"}'


def _latched(topic: str, msgtype: str, recorded: Optional[bool]) -> bool:
    """Return the recorded latching; without a record, robot descriptions count as latched."""
    if recorded is not None:
        return recorded
    # Bags written without QoS metadata (rosbags, ROS 1 without the latching header) would
    # otherwise replay robot_description as volatile, which a transient-local subscriber
    # (robot_state_publisher, invdyn_node) never matches.
    return topic.endswith('robot_description') and msgtype == 'std_msgs/msg/String'


def _is_latched(ext: object) -> Optional[bool]:
    if hasattr(ext, 'latching'):
        return None if ext.latching is None else bool(ext.latching)
    profiles = getattr(ext, 'offered_qos_profiles', ())
    if not profiles:
        return None
    return any(q.durability == QosDurability.TRANSIENT_LOCAL for q in profiles)


def _mcap_latched(chan: Channel) -> Optional[bool]:
    text = chan.metadata.get('offered_qos_profiles', '')
    try:
        profiles = yaml.safe_load(text) or []
    except yaml.YAMLError:
        return None
    if not isinstance(profiles, list) or not profiles:
        return None
    return any(isinstance(p, dict) and str(p.get('durability')) in ('transient_local', '1')
               for p in profiles)


def _schema_types(schema: Schema) -> dict:
    text = schema.data.decode('utf-8', errors='replace')
    if not text.strip():
        return {}
    try:
        if schema.encoding == 'ros2idl':
            sep = '=' * 80 + '\n'
            out: dict = {}
            for part in text.split(sep)[1:] if text.startswith(sep) else [text]:
                out.update(get_types_from_idl(part.split('\n', 1)[1] if text.startswith(sep)
                                              else part))
            return out
        return get_types_from_msg(text, schema.name)
    except Exception:  # noqa: B902 - fall back to the standard definitions
        return {}


class BagWriter:
    """
    A new rosbag2 MCAP bag (zstd chunks), written under a temporary name.

    The directory appears at `path` only when `close` succeeds, so an interrupted run never
    leaves a half bag under the final name. A context manager: an exception aborts the bag.
    """

    def __init__(self, path: str | os.PathLike, *, compress: bool = True,
                 overwrite: bool = False) -> None:
        """Prepare to write `path`; raise BagError if it exists and `overwrite` is False."""
        self.path = Path(path)
        if self.path.exists() and not overwrite:
            raise BagError(f'output bag {self.path} exists already')
        if self.path.exists() and not (self.path / 'metadata.yaml').is_file():
            # Only an earlier bag is ever replaced, never some other directory or file.
            raise BagError(f'output {self.path} exists and is not a rosbag2 bag: not replacing')
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmpdir = Path(tempfile.mkdtemp(prefix=f'.{self.path.name}.', dir=self.path.parent))
        self._writer = Writer(self._tmpdir / self.path.name, version=9,
                              storage_plugin=StoragePlugin.MCAP)
        if compress:
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._conns: dict[str, object] = {}
        self.count = 0

    def add_topic(self, topic: str, msgtype: str, *, latched: bool = False,
                  typestore=None) -> None:
        """Declare `topic` of `msgtype` (pkg/msg/Name); latched ones get transient local QoS."""
        if topic in self._conns:
            return
        store = typestore if typestore is not None and msgtype in typestore.fielddefs \
            else ros2_typestore()
        if msgtype not in store.fielddefs:
            raise BagError(f'output bag {self.path}: unknown message type {msgtype} for {topic}')
        self._conns[topic] = self._writer.add_connection(
            topic, msgtype, typestore=store,
            offered_qos_profiles=[LATCHED_QOS if latched else VOLATILE_QOS])

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        """Append ROS 2 CDR `data` on a declared `topic` at log time `stamp_ns` [ns]."""
        self._writer.write(self._conns[topic], int(stamp_ns), data)
        self.count += 1

    def close(self) -> Path:
        """Finish the bag and move it to its final name; return that path."""
        self._writer.close()
        if self.path.exists():
            shutil.rmtree(self.path)
        os.replace(self._tmpdir / self.path.name, self.path)
        shutil.rmtree(self._tmpdir, ignore_errors=True)
        return self.path

    def abort(self) -> None:
        """Drop everything written so far."""
        try:
            self._writer.abort()
        finally:
            shutil.rmtree(self._tmpdir, ignore_errors=True)

    def __enter__(self) -> 'BagWriter':
        """Return self."""
        return self

    def __exit__(self, exc_type, *exc) -> None:
        """Close on success, abort on an exception."""
        if exc_type is None:
            self.close()
        else:
            self.abort()
