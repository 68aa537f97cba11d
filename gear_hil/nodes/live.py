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

"""live_node: the run's topics streamed to Foxglove over WebSocket (foxglove-sdk), raw CDR.

Every topic a recording holds is a foxglove-sdk channel (message encoding ``cdr``, schema
encoding ``ros2msg`` with the recorder's schema texts, gear_hil.bag.definitions); each
message is forwarded as the bytes DDS delivered, with its simulation stamp as log time,
and /clock is broadcast as the server's time. Subscriptions are raw and best effort
(``VIEWER_QOS``), and the SDK queues at most ``backlog_messages`` per client, dropping the
oldest: a slow or absent client loses messages and never holds up the run.
"""

from __future__ import annotations

import foxglove
from gear_hil.bag.cdr import cdr_stamp_ns
from gear_hil.bag.definitions import message_definition, normalize_type_name
from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import live_url, LiveParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.runner import lean, run_node
from rclpy.node import Node

#: /clock is broadcast as the server's time at most this often (simulated ns), so that a
#: 1 kHz run does not send every client a time message per step.
TIME_PERIOD_NS = 10_000_000


class LiveNode(Node):
    """Forwards every recorded topic of the run to the clients of a Foxglove WebSocket server."""

    NODE_NAME = 'live_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, LiveParams)
        self.context_fg = foxglove.Context()
        self.channels = {}
        for topic in itf.recorded_topics(self.cfg.imu, self.cfg.controller_state):
            type_name = normalize_type_name(itf.TOPICS[topic])
            schema = foxglove.Schema(name=type_name, encoding='ros2msg',
                                     data=message_definition(type_name).encode())
            self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding='cdr',
                                                    context=self.context_fg)
        try:
            self.server = foxglove.start_server(
                name='gear_hil', host=self.cfg.host, port=self.cfg.port,
                capabilities=[foxglove.Capability.Time], context=self.context_fg,
                message_backlog_size=self.cfg.backlog_messages)
        except RuntimeError as exc:
            reason = str(exc).rsplit(': ', 1)[-1]  # 'FoxgloveError: Failed to bind port: ...'
            raise ParameterError('port', f'cannot listen on {self.cfg.host}:{self.cfg.port}: '
                                 f'{reason}') from None
        self.last_time_ns = -TIME_PERIOD_NS
        sub = itf.subscription_factory(self, self.cfg.realtime, raw=True)
        self.subs = [sub(topic, lambda data, c=channel: self._forward(c, data),
                         qos=itf.VIEWER_QOS) for topic, channel in self.channels.items()]
        self.clock = self.channels[itf.CLOCK]
        url = live_url(self.cfg.host, self.server.port)
        self.get_logger().info(f'live view on {url}: in Foxglove, Open connection > Foxglove '
                               f'WebSocket > {url} (or open {self.server.app_url()})')

    def _forward(self, channel, data: bytes) -> None:
        t_ns = cdr_stamp_ns(data)
        channel.log(data, log_time=t_ns)
        if channel is self.clock and t_ns - self.last_time_ns >= TIME_PERIOD_NS:
            self.last_time_ns = t_ns
            self.server.broadcast_time(t_ns)

    def close(self) -> None:
        """Stop the WebSocket server (its clients see the connection close)."""
        self.server.stop()


def main(args=None):
    """Entry point of live_node."""
    raise SystemExit(run_node(LiveNode, args))


if __name__ == '__main__':
    main()
