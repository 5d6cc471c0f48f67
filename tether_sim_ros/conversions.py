"""Plain message fields (tether_sim.messages) -> rclpy messages, and message types by name.

:func:`fill` is the one generic setter: it walks a nested dict of fields and sets them on an
rclpy message, creating the elements of message sequences (``nav_msgs/Path.poses``,
``DiagnosticArray.status``) from the field types rclpy reports. It is how the live nodes publish
exactly what the offline bag writer serializes.
"""

from __future__ import annotations

import importlib
from functools import lru_cache
from typing import Any

__all__ = ["fill", "message_class", "to_message"]


@lru_cache(maxsize=128)
def message_class(type_name: str) -> type:
    """The rclpy message class of ``pkg/msg/Type`` (or ``pkg/Type``)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise ValueError(f"{type_name!r} is not a message type name like 'std_msgs/msg/Header'")
    package, kind, name = parts
    module = importlib.import_module(f"{package}.{kind}")
    return getattr(module, name)


@lru_cache(maxsize=256)
def _field_types(cls: type) -> dict[str, str]:
    return dict(cls.get_fields_and_field_types())


def _element_class(field_type: str) -> type | None:
    """'sequence<geometry_msgs/PoseStamped>' -> PoseStamped; None for primitive sequences."""
    inner = field_type
    if inner.startswith("sequence<"):
        inner = inner[len("sequence<") : -1].split(",")[0]
    elif "[" in inner:
        inner = inner.split("[")[0]
    if "/" not in inner:
        return None
    return message_class(inner)


def fill(msg: Any, fields: dict[str, Any]) -> Any:
    """Set ``fields`` (nested dicts/lists of numbers and strings) on the rclpy message ``msg``; returns it."""
    types = _field_types(type(msg))
    for name, value in fields.items():
        field_type = types.get(name)
        if field_type is None:
            raise ValueError(f"{type(msg).__name__} has no field {name!r}")
        if isinstance(value, dict):
            fill(getattr(msg, name), value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            element = _element_class(field_type)
            if element is None:
                raise ValueError(f"{type(msg).__name__}.{name} ({field_type}) does not hold messages")
            setattr(msg, name, [fill(element(), item) for item in value])
        elif field_type == "octet" and isinstance(value, int):
            setattr(msg, name, bytes([value]))
        else:
            setattr(msg, name, value)
    return msg


def to_message(message: tuple[str, dict[str, Any]]) -> Any:
    """A plain message ``(type name, fields)`` as a new rclpy message."""
    type_name, fields = message
    return fill(message_class(type_name)(), fields)
