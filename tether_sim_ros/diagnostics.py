"""``/diagnostics`` from a node: the core's statuses (:class:`tether_sim.messages.DiagnosticStatus`) as one
diagnostic_msgs/DiagnosticArray, the same fields the offline bag writer serializes
(:func:`tether_sim.messages.diagnostics_message`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray

from tether_sim.messages import DiagnosticStatus, diagnostics_message

from .conversions import fill

__all__ = ["diagnostic_array", "publish_diagnostics"]


def diagnostic_array(stamp_ns: int, statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    """The DiagnosticArray of ``statuses`` stamped ``stamp_ns`` (ns)."""
    return fill(DiagnosticArray(), diagnostics_message(stamp_ns, statuses)[1])


def publish_diagnostics(publisher: Any, stamp_ns: int, statuses: Sequence[DiagnosticStatus]) -> None:
    """Publish ``statuses`` stamped ``stamp_ns`` (ns) on ``publisher`` (a DiagnosticArray publisher)."""
    publisher.publish(diagnostic_array(stamp_ns, statuses))
