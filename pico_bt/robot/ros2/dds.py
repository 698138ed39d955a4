"""The DDS plumbing both ends of a link share: a participant, ROS 2 topics, and a receiving thread.

:class:`Link` opens one DomainParticipant and creates readers and writers on
ROS 2 topics by their ROS names (``/a/b`` is the DDS topic ``rt/a/b``, the
type's DDS name comes from :mod:`~pico_bt.robot.ros2.msgs`). Its receiving
thread waits on a WaitSet and takes every sample as it arrives, so arrival
times and message counts are exact and the control loop's reads never block.
It hands each batch to a callback, on that thread: the callback must be short
and must not write DDS data (cyclonedds' advice for listeners, kept here).

Closing deletes the participant and everything in it.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import GuardCondition, InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from pico_bt.robot.ros2.names import ros_topic, ros_type

__all__ = ["Link"]

#: how long the receiving thread waits before it looks at its closing flag again
_WAIT_SLICE = duration(milliseconds=100)
#: samples taken per reader per wake-up (more stay queued for the next round)
_TAKE_BATCH = 256


def _delete(entity: Any) -> None:
    """Delete a cyclonedds entity now (and its children). The Python binding deletes an entity only when the
    object is collected; a bridge closed in a process that goes on (a test) must leave the domain at once."""
    entity.__del__()


class Link:
    """One DDS participant with ROS 2 readers and writers, and a thread that receives for the readers.

    ``on_samples(role, samples, arrived_s)``: called on the receiving thread
    with every valid sample taken from the reader of ``role`` and the
    ``time.monotonic()`` they were taken at.
    """

    def __init__(self, domain: int, on_samples: Callable[[str, list, float], None]) -> None:
        self.domain = domain
        self.participant = DomainParticipant(domain)
        self._publications = BuiltinDataReader(self.participant, BuiltinTopicDcpsPublication)
        self._on_samples = on_samples
        self._readers: dict[str, DataReader] = {}
        self._conditions: dict[str, ReadCondition] = {}
        self.writers: dict[str, DataWriter] = {}
        self._topics: dict[str, Topic] = {}
        self._waitset = WaitSet(self.participant)
        self._guard = GuardCondition(self.participant)
        self._waitset.attach(self._guard)
        self._closing = False
        self._thread: threading.Thread | None = None

    def _topic(self, name: str, msg_type: type, qos: Qos) -> Topic:
        """The DDS topic of the fully qualified ROS 2 topic ``name``: ``rt`` + name."""
        if name not in self._topics:
            self._topics[name] = Topic(self.participant, "rt" + name, msg_type, qos=qos)
        return self._topics[name]

    def add_reader(self, role: str, name: str, msg_type: type, qos: Qos) -> DataReader:
        """A reader of ROS 2 topic ``name`` (fully qualified) whose samples go to ``on_samples(role, ...)``;
        after each wake-up the readers are taken in the order they were added."""
        reader = DataReader(self.participant, self._topic(name, msg_type, qos), qos=qos)
        cond = ReadCondition(reader, SampleState.NotRead | ViewState.Any | InstanceState.Any)
        self._waitset.attach(cond)
        self._readers[role], self._conditions[role] = reader, cond
        return reader

    def add_writer(self, role: str, name: str, msg_type: type, qos: Qos) -> DataWriter:
        """A writer on ROS 2 topic ``name`` (fully qualified), kept as ``writers[role]``."""
        writer = DataWriter(self.participant, self._topic(name, msg_type, qos), qos=qos)
        self.writers[role] = writer
        return writer

    def start(self) -> None:
        """Start the receiving thread (after every reader is added)."""
        self._thread = threading.Thread(target=self._receive, name=f"dds-receive-{self.domain}", daemon=True)
        self._thread.start()

    def matched_writers(self, role: str) -> int:
        """How many writers the reader of ``role`` is matched with now."""
        return self._readers[role].get_subscription_matched_status().current_count

    def matched_readers(self, role: str) -> int:
        """How many readers the writer of ``role`` is matched with now."""
        return self.writers[role].get_publication_matched_status().current_count

    def published_topics(self) -> list[tuple[str, str]]:
        """(ROS topic, ROS type) of every ROS 2 topic other participants on this domain publish, as discovered
        so far, sorted (for a message that says what the robot does publish)."""
        own = self.participant.guid
        found = set()
        for ep in self._publications.read(N=1024):
            name = ros_topic(getattr(ep, "topic_name", "") or "")
            if name is not None and getattr(ep, "participant_key", None) != own:
                found.add((name, ros_type(ep.type_name)))
        return sorted(found)

    def _receive(self) -> None:
        while not self._closing:
            self._waitset.wait(_WAIT_SLICE)
            if self._closing:
                break
            for role, reader in self._readers.items():
                samples = reader.take(N=_TAKE_BATCH, condition=self._conditions[role])
                valid = [s for s in samples if s.sample_info is None or s.sample_info.valid_data]
                if valid:
                    self._on_samples(role, valid, time.monotonic())

    def close(self, ack_wall_s: float = 0.0) -> None:
        """Wait up to ``ack_wall_s`` for every reliable writer's data to be acknowledged, stop the thread,
        delete the participant. Safe to call twice."""
        if self._closing:
            return
        deadline = time.monotonic() + ack_wall_s
        for writer in self.writers.values():
            left = deadline - time.monotonic()
            if left > 0:
                try:
                    writer.wait_for_acks(duration(seconds=left))
                except Exception:        # a best-effort writer or a timeout: nothing more to wait for
                    pass
        self._closing = True
        self._guard.set(True)
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        _delete(self.participant)
