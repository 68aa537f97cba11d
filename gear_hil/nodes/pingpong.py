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

"""A bare rclpy ping-pong between two processes: the DDS round-trip baseline of the bench.

``python -m gear_hil.nodes.pingpong pong`` echoes /gear_hil_bench/ping on /gear_hil_bench/pong;
``python -m gear_hil.nodes.pingpong ping N [events|single|raw]`` sends N JointState messages one
at a time and prints ``round_trips_per_s p50_us p99_us``. Same message type and QoS as the
lockstep contract. ``raw`` (both sides): EventsExecutor with raw subscriptions and CDR bytes
published, as the nodes' hot path (gear_hil.contract.messages.RAW).
"""

from __future__ import annotations

import sys
import time

from gear_hil.contract import messages as itf
from gear_hil.nodes.peers import PeerGate
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor


def main(argv=None) -> int:
    """Run the ping or the pong side."""
    argv = sys.argv[1:] if argv is None else argv
    role = argv[0]
    kind = argv[2] if len(argv) > 2 else 'events'
    if kind not in ('events', 'single', 'raw'):
        print(f'pingpong: unknown mode {kind!r} (events, single or raw)', file=sys.stderr)
        return 2
    raw = kind == 'raw'
    rclpy.init()
    node = rclpy.create_node(f'gear_hil_{role}', enable_rosout=False,
                             start_parameter_services=False)
    js = itf.MESSAGE_TYPES['sensor_msgs/msg/JointState']
    executor = SingleThreadedExecutor() if kind == 'single' else EventsExecutor()
    executor.add_node(node)
    try:
        if role == 'pong':
            pub = node.create_publisher(js, '/gear_hil_bench/pong', itf.LOCKSTEP_QOS)
            node.create_subscription(js, '/gear_hil_bench/ping', pub.publish, itf.LOCKSTEP_QOS,
                                     raw=raw)
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.2)
            return 0
        n = int(argv[1])
        peers = PeerGate(node, hold_s=0.5)  # matched for 0.5 s: both writers know
        pub = node.create_publisher(js, '/gear_hil_bench/ping', itf.LOCKSTEP_QOS,
                                    event_callbacks=peers.publisher_events('ping'))
        got = []
        node.create_subscription(js, '/gear_hil_bench/pong', got.append, itf.LOCKSTEP_QOS,
                                 event_callbacks=peers.subscription_events('pong'), raw=raw)
        if not peers.wait(executor, 30):
            print('pong never connected', file=sys.stderr)
            return 1
        valve = itf.RAW[itf.valve_topic('nose')]
        msg = valve.encode(0, (0.0,)) if raw else itf.valve_msg('nose', 0, 0.0)
        rtt = []
        start = time.perf_counter()
        for i in range(n):
            t = time.perf_counter()
            pub.publish(msg)
            while len(got) <= i:
                executor.spin_once(timeout_sec=1.0)
            rtt.append(time.perf_counter() - t)
        total = time.perf_counter() - start
        p50, p99 = np.percentile(rtt, [50, 99]) * 1e6
        print(f'{n / total:.0f} {p50:.0f} {p99:.0f}')
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        executor.shutdown()  # before the node goes: see gear_hil.nodes.runner.run_node
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
