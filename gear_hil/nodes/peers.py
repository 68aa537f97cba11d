# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The one wait of every node for its DDS peers, on rclpy's matched events (no polling).

A node names each endpoint it waits on and the peers that endpoint needs, and passes
:meth:`PeerGate.matched` as the endpoint's ``matched`` event callback when it creates it
(the contract factories take it as ``matched=``; :meth:`PeerGate.publisher_events` and
:meth:`PeerGate.subscription_events` build whole event callbacks for other endpoints).
rclpy calls it with the endpoint's ``current_count`` whenever a peer is matched or leaves,
from the node's executor. The gate is :meth:`ready` while every endpoint has its peers.

A condition that is no DDS match (the recorder's ready status) is an entry like the
others, counted with :meth:`update`. With ``hold_s``, ``on_ready`` runs once the gate
has been ready for that long without a break (matching is seen from each side
separately: the hold lets every writer also know every reader); :meth:`wait` spins an
executor until then, for a node that does not spin on its own.
"""

from __future__ import annotations

import time
from typing import Callable, Hashable

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks


class PeerGate:
    """Matched-peer counts of a node's endpoints, against what each needs.

    Parameters
    ----------
    node : rclpy.node.Node, optional
        Needed with ``hold_s`` > 0: the hold is a timer of this node.
    hold_s : float
        How long the gate must stay ready before ``on_ready`` runs (0: at once).
    on_ready : callable, optional
        Called (no arguments) each time the gate has become ready and held for ``hold_s``.

    """

    def __init__(self, node=None, hold_s: float = 0.0,
                 on_ready: Callable[[], None] | None = None):
        self._need: dict[Hashable, int] = {}
        self._count: dict[Hashable, int] = {}
        self._on_ready = on_ready
        self._ready = self.held = False  # what ready() was at the last change
        self._timer = None
        if hold_s > 0.0:
            self._timer = node.create_timer(hold_s, self._hold_over)
            self._timer.cancel()

    def matched(self, name: Hashable, need: int = 1) -> Callable[[object], None]:
        """Watch endpoint ``name`` (``need`` peers); return its ``matched`` event callback."""
        self._count.setdefault(name, 0)
        self.require(name, need)
        return lambda info: self.update(name, info.current_count)

    def publisher_events(self, name: Hashable, need: int = 1) -> PublisherEventCallbacks:
        """Event callbacks of a publisher watched as ``name`` (rclpy's defaults kept)."""
        return PublisherEventCallbacks(matched=self.matched(name, need))

    def subscription_events(self, name: Hashable, need: int = 1) -> SubscriptionEventCallbacks:
        """Event callbacks of a subscription watched as ``name`` (rclpy's defaults kept)."""
        return SubscriptionEventCallbacks(matched=self.matched(name, need))

    def require(self, name: Hashable, need: int) -> None:
        """Set how many peers (or, for a condition, what count) ``name`` needs."""
        self._count.setdefault(name, 0)
        self._need[name] = need
        self._changed()

    def update(self, name: Hashable, count: int) -> None:
        """Set the matched count of ``name`` (the matched event's ``current_count``)."""
        self._count[name] = count
        self._changed()

    def count(self, name: Hashable) -> int:
        """Return the peers ``name`` is matched to now."""
        return self._count[name]

    def missing(self) -> list:
        """Return the names short of their peers, in the order they were first watched."""
        return [n for n, c in self._count.items() if c < self._need[n]]

    def ready(self) -> bool:
        """Return whether every endpoint has its peers now."""
        return not self.missing()

    def _changed(self) -> None:
        ready = self.ready()
        if ready == self._ready:
            return
        self._ready, self.held = ready, False
        if self._timer is None:
            if ready:
                self._hold_over()
        elif ready:  # the hold starts again after every break
            self._timer.reset()
        else:
            self._timer.cancel()

    def _hold_over(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
        if self._ready and not self.held:
            self.held = True
            if self._on_ready is not None:
                self._on_ready()

    def wait(self, executor, timeout_s: float) -> bool:
        """Spin ``executor`` until the gate is ready and held, at most ``timeout_s``.

        For a node that does not spin on its own; the executor must hold the node of
        ``hold_s``. Returns whether the gate held (then :meth:`missing` is empty).
        """
        end = time.monotonic() + timeout_s
        while not self.held and (left := end - time.monotonic()) > 0.0:
            executor.spin_once(timeout_sec=left)
        return self.held
