"""ROS 2 names on the DDS wire.

ROS 2 (design article "Topic and Service name mapping to DDS") puts the ROS
topic ``/a/b`` on the DDS topic ``rt/a/b``, and the message type
``pkg/msg/Name`` on the DDS type ``pkg::msg::dds_::Name_``. A relative name
(``scan``, ``odometry/filtered``, as the course's ROS 2 configuration writes
them) is resolved against a namespace, ``/`` for a node at the root.

A valid name (rcl's ``rcl_validate_topic_name``, without substitutions): tokens of
letters, digits and underscores, separated by single ``/``; no token starts
with a digit; no trailing ``/``. ``~`` and ``{}`` substitutions need a node
name and are not supported.
"""
from __future__ import annotations

import re

__all__ = ["TopicNameError", "resolve", "dds_topic", "dds_type", "ros_topic", "ros_type", "check_name",
           "check_namespace", "ROS_TOPIC_PREFIX"]

#: the prefix ROS 2 gives every topic on DDS (services and actions have others)
ROS_TOPIC_PREFIX = "rt"

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class TopicNameError(ValueError):
    """A topic name or namespace that ROS 2 would refuse (the message says which rule)."""


def check_name(name: str, what: str = "topic name") -> str | None:
    """What is wrong with ``name`` as a ROS 2 topic name (absolute or relative), or None."""
    if not isinstance(name, str) or not name:
        return f"{what} is empty"
    if name == "/":
        return f"{what} '/' names no topic"
    if "~" in name or "{" in name or "}" in name:
        return f"{what} {name!r}: '~' and '{{}}' substitutions are not supported (write the name out)"
    if name.endswith("/"):
        return f"{what} {name!r} ends in '/'"
    body = name[1:] if name.startswith("/") else name
    for token in body.split("/"):
        if not token:
            return f"{what} {name!r} has an empty token ('//')"
        if not _TOKEN.fullmatch(token):
            if token[0].isdigit():
                return f"{what} {name!r}: the token {token!r} starts with a digit"
            return f"{what} {name!r}: the token {token!r} holds a character other than letters, digits, '_'"
    return None


def check_namespace(namespace: str) -> str | None:
    """What is wrong with ``namespace`` (absolute: ``/`` or ``/a/b``), or None."""
    if namespace == "/":
        return None
    if not isinstance(namespace, str) or not namespace.startswith("/"):
        return f"namespace {namespace!r} must be absolute (start with '/')"
    return check_name(namespace, "namespace")


def resolve(name: str, namespace: str = "/") -> str:
    """The fully qualified ROS 2 name of ``name``: itself if absolute, else ``namespace/name``.

    Raises :class:`TopicNameError` when either breaks a rule above.
    """
    problem = check_name(name) or check_namespace(namespace)
    if problem:
        raise TopicNameError(problem)
    if name.startswith("/"):
        return name
    return f"/{name}" if namespace == "/" else f"{namespace}/{name}"


def dds_topic(name: str, namespace: str = "/") -> str:
    """The DDS topic ROS 2 uses for the topic ``name``: ``rt`` + the fully qualified name."""
    return ROS_TOPIC_PREFIX + resolve(name, namespace)


def dds_type(ros_type: str) -> str:
    """``pkg/msg/Name`` -> ``pkg::msg::dds_::Name_`` (rosidl's DDS type name)."""
    parts = ros_type.split("/")
    if len(parts) != 3 or not all(parts):
        raise TopicNameError(f"message type {ros_type!r} is not pkg/msg/Name")
    pkg, kind, name = parts
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_topic(dds_name: str) -> str | None:
    """The ROS 2 topic a DDS topic carries (``rt/a/b`` -> ``/a/b``), or None for a DDS topic that is not
    a ROS 2 topic (services, actions, DDS's own)."""
    prefix = ROS_TOPIC_PREFIX + "/"
    return dds_name[len(ROS_TOPIC_PREFIX):] if dds_name.startswith(prefix) else None


def ros_type(dds_type_name: str) -> str:
    """``pkg::msg::dds_::Name_`` -> ``pkg/msg/Name``; any other DDS type name is returned as it is."""
    parts = dds_type_name.split("::")
    if len(parts) == 4 and parts[2] == "dds_" and parts[3].endswith("_"):
        return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"
    return dds_type_name
