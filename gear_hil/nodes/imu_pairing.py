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

"""A controller's strut samples paired with the IMU samples of the same stamp (pure).

A law that needs the airframe IMU answers the strut sample of t_k with the IMU sample of
t_k: exact-time pairing, so a lockstep run is as deterministic as without the IMU. The two
topics arrive in either order; a strut sample waits for its IMU sample and an IMU sample
for its strut sample. A strut sample is answered without one (NaN: the controller's safety
layer makes that a bad sample, the safe position) when

- a newer strut or IMU sample shows its IMU sample was lost (real time), or
- nothing publishes the IMU topic (a plant without ``publish_imu``, a rig without an IMU;
  the node says so only in real time: in lockstep a strut sample always waits, so that a
  late matched event cannot change an answer).

A strut sample of a stamp answered already (a duplicate) is dropped; one older than the last
answered starts a new timeline (a restarted plant): IMU samples left from the old one are
dropped, so none is ever paired across two runs.
"""

from __future__ import annotations

import math
from typing import Any

from gear_hil.contract.errors import BadSample

#: IMU samples kept while they wait for their strut samples (newest first kept).
KEEP = 64


class ImuPairing:
    """Pairs strut samples ``(t_ns, values)`` with IMU accelerations of the same ``t_ns``.

    ``add_strut`` and ``add_imu`` return the samples now ready, oldest first, each as
    ``(t_ns, values, accel)`` with ``accel`` NaN where its IMU sample was lost.
    """

    def __init__(self):
        self._imu: dict[int, float] = {}
        self._waiting: tuple[int, Any] | None = None
        self._answered: int | None = None  # stamp of the last strut sample given out
        self.lost = 0  # strut samples answered without their IMU sample

    def add_strut(self, t_ns: int, values: Any, imu_published: bool = True
                  ) -> list[tuple[int, Any, float]]:
        """Take the strut sample of ``t_ns``; ``imu_published``: an IMU publisher is matched."""
        out = []
        last = self._answered
        if last is not None and t_ns <= last:
            if t_ns == last:
                return out  # answered already
            # A new timeline: what waits, and IMU samples newer than the old run's last
            # answer (their strut samples never came), belong to the old run.
            self._waiting = None
            self._imu = {t: a for t, a in self._imu.items() if t <= last}
            self._answered = None
        if self._waiting is not None:
            if self._waiting[0] == t_ns:
                return out  # the same sample again: it waits already
            out.append(self._unpaired())
        accel = self._imu.pop(t_ns, None)
        for old in [t for t in self._imu if t < t_ns]:
            del self._imu[old]  # its strut sample was lost or came earlier: never used
        if accel is not None:
            self._answered = t_ns
            out.append((t_ns, values, accel))
        elif not imu_published:
            self._waiting = (t_ns, values)
            out.append(self._unpaired())
        else:
            self._waiting = (t_ns, values)
        return out

    def add_imu(self, t_ns: int, accel: float) -> list[tuple[int, Any, float]]:
        """Take the IMU sample of ``t_ns`` (NaN for a malformed one)."""
        waiting = self._waiting
        if waiting is not None and waiting[0] == t_ns:
            self._waiting = None
            self._answered = t_ns
            return [(t_ns, waiting[1], accel)]
        out = [self._unpaired()] if waiting is not None and waiting[0] < t_ns else []
        if waiting is None or waiting[0] < t_ns:
            self._imu[t_ns] = accel
            if len(self._imu) > KEEP:
                del self._imu[min(self._imu)]
        return out

    def _unpaired(self) -> tuple[int, Any, float]:
        t_ns, values = self._waiting
        self._waiting = None
        self._answered = t_ns
        self.lost += 1
        return t_ns, values, math.nan


class ImuFeed:
    """One gear's airframe IMU as a controller node reads it: decoding, peers, pairing.

    ``decode(data) -> (t_ns, (accel,))`` is the topic's raw codec (it raises
    :class:`~gear_hil.contract.errors.BadSample`); ``warn`` the node's logger's warning.
    In lockstep a strut sample always waits for its IMU sample; in real time it is answered
    at once, without one, while no IMU publisher is matched. The first strut sample seen
    without a matched IMU publisher is logged, naming the topic and the law.
    """

    def __init__(self, topic: str, decode, realtime: bool, warn, law: str):
        self.topic, self.decode, self.realtime = topic, decode, realtime
        self.warn, self.law = warn, law
        self.pairing = ImuPairing()
        self.publishers = 0
        self.unreadable = 0
        self._said = False
        self._strut_since: int | None = None  # steady time of the first strut sample
        self.imu_seen = False  # an IMU publisher was matched at least once

    def matched(self, status) -> None:
        """Take the subscription's matched event (its ``current_count``)."""
        self.publishers = status.current_count
        self.imu_seen = self.imu_seen or self.publishers > 0

    def strut_matched(self, status) -> None:
        """Take the gear's strut subscription's matched event: none left restarts the wait."""
        if status.current_count == 0:
            self._strut_since = None

    def refusal(self, now_ns: int, wait_s: float) -> str | None:
        """Return why the law cannot run, or None: strut samples and never an IMU publisher.

        The gear's strut samples have come for ``wait_s`` of steady time (since the first
        one, :meth:`add_strut`) and nothing has published its IMU topic: the plant or rig
        bridge that sends them (perhaps through fault_node) has no IMU, and a law
        that needs it would only ever command the safe position. Once an IMU publisher has
        been matched the question is settled: an IMU lost later is a fault of the run (bad
        samples, the safe position), not a reason to refuse.
        """
        since = self._strut_since
        if self.imu_seen or since is None or now_ns - since < wait_s * 1e9:
            return None
        return (f'{self.law!r} needs the airframe IMU, and nothing publishes {self.topic} '
                f'while the strut samples have come for {wait_s:g} s: the plant or rig '
                'bridge has no IMU (plant_node: publish_imu:=true); run a law without it '
                '(e.g. compensated-skyhook with skyhook_damping_n_s_per_m: 0.0)')

    def add_strut(self, t_ns: int, values: Any, now_ns: int = 0) -> list[tuple[int, Any, float]]:
        """Take the gear's strut sample, received at steady time ``now_ns``.

        Return the samples ready (:class:`ImuPairing`).
        """
        if self._strut_since is None:
            self._strut_since = now_ns  # the wait of :meth:`refusal` starts here
        if not self.publishers and not self._said:  # once: say why
            self._said = True
            self.warn(f'nothing publishes {self.topic} (yet), which {self.law!r} needs: '
                      'plant_node publish_imu:=true, or a rig bridge with an IMU')
        return self.pairing.add_strut(t_ns, values, self.publishers > 0 or not self.realtime)

    def add_imu(self, data: bytes) -> list[tuple[int, Any, float]]:
        """Take the raw bytes of one IMU message; return the samples ready."""
        try:
            t_ns, (accel,) = self.decode(data)
        except BadSample as bad:  # the wrong frame: its strut sample is a bad sample
            if bad.stamp_ns is None:
                self.unreadable += 1
                return []
            t_ns, accel = bad.stamp_ns, math.nan
        return self.pairing.add_imu(t_ns, accel)
