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

"""A controller node's live parameters over ROS (the rclpy side of gear_control.live).

:func:`serve` starts the node's standard parameter services (``ros2 param``, ``gear-hil
param``) when its law has live parameters, and registers the set callbacks: rclpy checks
the type, range and read-only flag of each parameter, then the on-set callback validates
the whole request as one change (:meth:`~gear_control.live.LiveLaw.prepare`; refused: the
one-line reason, nothing changed), and the post-set callback, once rclpy has taken the
values, commits it: the node's next sample runs with it. Each change goes on /diagnostics
as the status ``<node name>: parameters`` (hardware_id: the gear of a pid_node; ``none``
for the central node, whose law is no single gear's), stamped with the last sample
answered before it (the change applies from the next stamp on; a change before the first
sample is stamped 0); the recorder records it. A request of several parameters
(``gear-hil param set`` with several, rclpy's ``set_parameters_atomically``) is one change
and one status. Any exception of the law's checks is a refusal; one of its commit (a user
law's bug: the built-in laws' only assign) is an ERROR status saying so, and the node runs
on with the law as the commit left it.
"""

from __future__ import annotations

from typing import Sequence

from gear_control.live import Change, LiveLaw, value_at
from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter_service import ParameterService


class LiveParams:
    """The set callbacks of one node's live parameters (see the module docstring)."""

    def __init__(self, node: Node, live: LiveLaw, safes: Sequence, pub_diag,
                 hardware_id: str = itf.NO_HARDWARE):
        self.node, self.live, self.safes, self.pub_diag = node, live, list(safes), pub_diag
        # the status a change is reported in: pid_left_main: parameters
        self.status_name = itf.status_name(node.get_name(), itf.PARAMETERS_TASK)
        self.hardware_id = hardware_id
        self.changes = 0
        self._pending: tuple[tuple[str, ...], Change] | None = None
        # rclpy declares use_sim_time writable; these nodes stamp by the samples, not by
        # the node clock: read-only, so that every writable parameter is a live one.
        node.set_descriptor('use_sim_time', ParameterDescriptor(
            type=ParameterType.PARAMETER_BOOL, read_only=True,
            description='not used: the controller stamps by its samples'))
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._commit)
        if getattr(node, '_parameter_service', None) is None:  # lean() turned them off
            node._parameter_service = ParameterService(node)

    def _check(self, params) -> SetParametersResult:
        self._pending = None
        try:
            change = self.live.prepare({p.name: p.value for p in params})
        except Exception as exc:  # ParameterError: one line; else not ours, still a refusal
            reason = str(exc) if isinstance(exc, ParameterError) else (
                f'{type(exc).__name__}: {exc}')
            self.node.get_logger().warning(f'parameters refused: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        self._pending = tuple(p.name for p in params), change
        return SetParametersResult(successful=True)

    def _commit(self, params) -> None:
        pending, self._pending = self._pending, None
        if pending is None or pending[0] != tuple(p.name for p in params):
            return  # not a request this callback checked (cannot happen: it checks all)
        change = pending[1]
        stamps = [s.last_stamp_ns for s in self.safes if s.last_stamp_ns is not None]
        stamp = max(stamps, default=0)
        self.changes += 1
        try:
            self.live.apply(change)
        except Exception as exc:  # a user law's commit: report it, keep the node running
            committed = self.live.params is change.params
            message = (f'commit of {change.summary()} raised {type(exc).__name__}: {exc}; '
                       'the law runs on as that commit left it (' + (
                           'committed; its on_commit failed' if committed else
                           'perhaps part of the change') + ')')
            self._publish(stamp, itf.ERROR, message, change)
            self.node.get_logger().error(f'parameters after t = {stamp / 1e9:.6g} s: '
                                         f'{message}')
            return
        self._publish(stamp, itf.OK, f'set {change.summary()}', change)
        self.node.get_logger().info(f'parameters set after t = {stamp / 1e9:.6g} s: '
                                    f'{change.summary()}')

    def _publish(self, stamp: int, level: int, message: str, change: Change) -> None:
        self.pub_diag.publish(itf.diagnostics_msg(
            stamp, self.status_name, level, message,
            {**change.values, 'changes': self.changes}, self.hardware_id))


def serve(node: Node, law, safes: Sequence, pub_diag,
          hardware_id: str | None = None) -> LiveParams | None:
    """Serve the live parameters of ``law`` (a NodeLaw) on ``node``; None if it has none.

    ``safes`` are the node's SafeControllers (their last stamps date a change; a PID's
    ``output_limit_m`` is their command limit too); ``pub_diag`` its /diagnostics publisher;
    ``hardware_id`` that of its status (default: the node's ``gear``, a pid_node's, else
    ``none``).
    """
    if hardware_id is None:
        hardware_id = getattr(node, 'gear', None) or itf.NO_HARDWARE
    if not law.live:
        return None

    def on_commit(params) -> None:
        for safe in safes:
            safe.limit_m = float(value_at(params, law.limit_field))
    live = LiveLaw(law.law, law.law_params, law.live, law.prefix, law.to_law,
                   on_commit if law.limit_field else None)
    return LiveParams(node, live, safes, pub_diag, hardware_id)
