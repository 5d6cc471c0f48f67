"""Which endpoints of a node have a peer: lazy publishing and skipped takes for a node stepping at 50 Hz."""

from __future__ import annotations

from typing import Any

from rclpy.exceptions import InvalidHandle

__all__ = ["MatchedEndpoints"]


class MatchedEndpoints:
    """Which of a node's endpoints have a peer matched now: subscribers for a publisher, publishers for a
    subscription (DDS discovery's own count), refreshed one endpoint per :meth:`refresh` in turn.

    Real time at 50 Hz: a message published with nobody matched still costs the DDS a write (about 30 us
    of CPU, most of it cold caches after the step's sleep), and an empty take on a subscription nobody
    publishes on costs another call, so the node skips both. Asking every endpoint at every step would
    cost as much as it saves; one per step (``refresh``, from the step) keeps each answer at most
    ``len(endpoints)`` steps old. Losing nothing: the outputs are VOLATILE (a subscriber only ever gets
    what is published after it matched, a moment discovery decides anyway), and a command on a
    subscription not yet seen as matched waits in the DDS history until the take (the winch commands;
    /wind is taken at every step).
    """

    def __init__(self, endpoints: dict[str, Any]) -> None:
        """``endpoints``: rclpy publishers and subscriptions (or anything with their count methods) by name."""
        self._endpoints = endpoints
        self._names = list(endpoints)
        self._next = 0
        self.matched: dict[str, bool] = {}
        self.refresh_all()

    def _count(self, name: str) -> int:
        endpoint = self._endpoints[name]
        try:
            if hasattr(endpoint, "get_subscription_count"):  # a publisher
                return int(endpoint.get_subscription_count())
            return int(endpoint.get_publisher_count())
        except InvalidHandle:  # destroyed: the node is shutting down
            return 0

    def refresh_all(self) -> None:
        """Ask every endpoint now (at the start, when the first answers matter)."""
        self.matched = {name: self._count(name) > 0 for name in self._names}

    def refresh_unmatched(self) -> None:
        """Ask every endpoint that has no peer yet (a fast-mode run, where a subscriber that matched must hear the
        very next step, not one up to ``len(endpoints)`` steps later: two runs then record the same messages)."""
        for name, matched in self.matched.items():
            if not matched:
                self.matched[name] = self._count(name) > 0

    def refresh(self) -> None:
        """Ask the next endpoint in turn."""
        name = self._names[self._next]
        self._next = (self._next + 1) % len(self._names)
        self.matched[name] = self._count(name) > 0
