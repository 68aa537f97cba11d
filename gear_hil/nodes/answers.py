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

"""What a controller node does with its safety layer's decisions (pid_node, the central node).

:func:`answer` publishes a decision's valve command, its controller state and, when it
reports, its /diagnostics status and log line; :func:`state_publisher` makes the controller
state's publisher (contract v1.2); :func:`end_of_run` hands the plant's last status to the
safety layer; :func:`watch_imu` ends a node whose law needs an IMU that nothing publishes.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Mapping, Sequence

from gear_control.safety import Decision, end_of_run_step, FAULT_REPORT, RESUMED_REPORT
from gear_control.state import ControllerState
from gear_hil.contract import messages as itf
from rclpy.clock import Clock, ClockType
from rclpy.task import Future


def state_publisher(node, gear: str, safe, enabled: bool
                    ) -> Callable[[Decision], None] | None:
    """Return ``publish(d)``: ``gear``'s controller state after decision ``d``, or None.

    None when not ``enabled`` (the node's ``publish_state``). The names are fixed now, from
    ``safe``'s law (gear_control.state); each message is raw CDR, stamped as the command.
    """
    if not enabled:
        return None
    state = ControllerState(safe)
    raw = itf.controller_state_raw(gear, state.names)
    pub = itf.publisher_factory(node, node.cfg.realtime)(itf.controller_state_topic(gear))
    return lambda d: pub.publish(raw.encode(d.stamp_ns, state.values(d)))


def answer(d: Decision, safe, pub_valve, valve: itf.RawTopic, pub_diag, status_name: str,
           values: Callable[[], Mapping[str, Any]], log, who: str = '',
           hardware_id: str = itf.NO_HARDWARE,
           state: Callable[[Decision], None] | None = None) -> None:
    """Publish decision ``d`` of ``safe`` (a SafeController) for one gear.

    The valve command goes out as raw CDR (``valve``, the gear's codec), then, with
    ``state`` (of :func:`state_publisher`), the controller state; a report adds the status
    ``status_name`` (``pid_nose: safety``) of ``hardware_id`` (the gear) with ``safe``'s
    values and ``values()`` (called only then) and, for a fault or a resume, a line on
    ``log`` (the node's logger), prefixed with ``who``.
    """
    if d.command_m is not None:
        pub_valve.publish(valve.encode(d.stamp_ns, (d.command_m,)))
        if state is not None:
            state(d)
    if d.report is None:
        return
    pub_diag.publish(itf.diagnostics_msg(d.stamp_ns, status_name,
                                         itf.ERROR if safe.faulted else itf.OK, safe.message,
                                         {**safe.status_values(), **values()}, hardware_id))
    if d.report == FAULT_REPORT:
        log.error(f'{who}{safe.message}; commanding the safe position')
    elif d.report == RESUMED_REPORT:
        log.info(f'{who}good strut data again; control resumed')


def end_of_run(safe, msg) -> None:
    """Tell ``safe`` (``end_of_data``) when a /diagnostics message has the plant's last status."""
    for st in msg.status:
        n_steps = end_of_run_step(st.name, {kv.key: kv.value for kv in st.values})
        if n_steps is not None:
            safe.end_of_data(n_steps)


def watch_imu(node, feeds: Sequence, wait_s: float) -> None:
    """End ``node`` with exit code 2 and one ERROR line if a gear's bridge has no IMU.

    Every quarter second (steady clock) each ImuFeed of ``feeds`` is asked for its
    ``refusal``; the first one ends the spin (``node.done``, ``node.exit_code``), so a law
    that needs the IMU never runs on a plant or rig bridge without one. The watch ends once
    every feed has seen an IMU publisher.
    """
    node.done, node.exit_code = Future(), 0

    def check() -> None:
        if all(feed.imu_seen for feed in feeds):
            timer.cancel()
            return
        now = time.monotonic_ns()
        for feed in feeds:
            why = feed.refusal(now, wait_s)
            if why is not None and not node.done.done():
                timer.cancel()
                node.get_logger().error(f'cannot run: {why}')
                node.exit_code = 2
                node.done.set_result(True)
                return

    timer = node.create_timer(0.25, check, clock=Clock(clock_type=ClockType.STEADY_TIME))
