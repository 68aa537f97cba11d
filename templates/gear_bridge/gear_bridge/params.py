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

"""The bridge's ROS parameters: one frozen dataclass, validated when built (no ROS here).

The node declares each field as a read-only ROS parameter with its description, unit and
range (gear_hil.contract.ros_params.declare_params): ``ros2 param describe`` shows them,
and a bad value or an unknown name stops the node with one line naming it.
"""

from __future__ import annotations

from dataclasses import dataclass

from gear_bridge.driver import DRIVERS
from gear_hil.base.params import param, Params


def _known_driver(name: str) -> None:
    if name and name not in DRIVERS:
        raise ValueError(f'unknown driver {name!r}; known: {", ".join(DRIVERS)}')


@dataclass(frozen=True)
class BridgeParams(Params):
    """gear_bridge node parameters (all read-only)."""

    driver: str = param('', 'the rig driver, a name in gear_bridge.driver.DRIVERS (add '
                        'yours there); none by default: configure fails until one is named '
                        '(fake: gear_sim airframe instead of a rig)', check=_known_driver)
    hardware_id: str = param('', 'diagnostic_updater hardware_id of the /diagnostics '
                             'status: the rig (e.g. its name and serial number); empty: '
                             '<driver> rig')
    dt_s: float = param(0.002, 'step period 1/rate; the controllers must run at the same '
                        'dt_s', unit='s', min=0.0001, max=0.1)
    command_timeout_s: float = param(0.02, 'a valve command older than this (its stamp '
                                     'against the step) is stale: the valve goes to the '
                                     'safe position', unit='s', min=0.0, max=1.0)
    spool_limit_m: float = param(0.001, 'valve spool travel: every command is clipped to '
                                 '+-this before it reaches the valve drive', unit='m',
                                 min=0.0, min_exclusive=True, max=0.01)
    start_time_s: float = param(0.0, 'stamp of the first step (a restarted bridge goes on '
                                'from the current step)', unit='s', min=0.0)
    publish_imu: bool = param(False, 'publish /gear/<gear>/imu (contract v1.1) from the '
                              "driver's attachment accelerations")
    realtime_priority: int = param(50, 'SCHED_FIFO priority of every thread, the stepping '
                                   'thread one above (at 99, the same; 0: normal '
                                   'scheduling)', min=0, max=99)
    diagnostics_period_s: float = param(1.0, 'period of the /diagnostics status', unit='s',
                                        min=0.01, max=60.0)
