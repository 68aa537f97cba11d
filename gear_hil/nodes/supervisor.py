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

"""The eyes and voice of ``gear-hil run`` on the run's ROS domain (a child process of it).

``gear-hil run`` itself imports no rclpy (gear_hil/stack/run.py is pure); when a scenario has node
faults it starts this node with pipes on stdin and stdout:

- stdout: ``clock <ns>`` each time the simulation time it has seen changes, at most every
  ``--period`` seconds of wall time (default 0.005 s), from /clock (or the topic given with
  ``--clock-topic``, the relay's input when /clock itself is faulted); and ``matched <n>``
  whenever the number of /diagnostics readers of its publisher changes.
- stdin: one JSON object per line, ``{"level": 0|1|2, "message": str, "values": {...}}``,
  each published on /diagnostics as status ``gear_hil_supervisor: processes``, stamped with
  the newest simulation time seen (so the recorder writes it where it happened).

It ends when stdin closes (``gear-hil run`` gone, however it went) or on SIGINT/SIGTERM.
It has no ROS parameters: it is an internal part of ``gear-hil run``, configured by it.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading

from gear_hil.contract import messages as itf
from gear_hil.nodes.peers import PeerGate
from gear_hil.nodes.runner import lean, run_node
from rclpy.node import Node
from rclpy.task import Future


def parse_request(line: str) -> tuple[int, str, dict]:
    """Return (level, message, values) of one stdin line; ValueError if malformed."""
    doc = json.loads(line)
    level = doc.get('level', itf.OK) if isinstance(doc, dict) else None
    if level not in (itf.OK, itf.WARN, itf.ERROR) or not isinstance(doc.get('message'), str):
        raise ValueError(f'not a status request: {line!r}')
    values = doc.get('values') or {}
    if not isinstance(values, dict):
        raise ValueError(f'values must be a mapping: {line!r}')
    return level, doc['message'], values


def parse_options(argv: list[str]) -> argparse.Namespace:
    """Return the supervisor's own options (those before ``--ros-args``)."""
    parser = argparse.ArgumentParser(prog='gear_hil.nodes.supervisor')
    parser.add_argument('--realtime', action='store_true')
    parser.add_argument('--clock-topic', default=itf.CLOCK)
    parser.add_argument('--period', type=float, default=0.005)
    return parser.parse_args(argv)


class SupervisorNode(Node):
    """Reports simulation time on stdout and publishes the supervisor's statuses."""

    NODE_NAME = 'gear_hil_supervisor'

    def __init__(self, options: argparse.Namespace | None = None, stream=None, out=None,
                 **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        options = options or parse_options([])
        self._in = sys.stdin if stream is None else stream
        self._out = sys.stdout if out is None else out
        self.done = Future()
        self.t_ns = -1
        self._said_ns = -1
        self._matched = -1
        self.peers = PeerGate()  # the /diagnostics readers, reported as 'matched <n>'
        self.pub_diag = itf.publisher_factory(self, options.realtime)(
            itf.DIAGNOSTICS, matched=self.peers.matched(itf.DIAGNOSTICS))
        # Only the newest time matters: no backlog when lockstep runs faster than the wall.
        itf.subscription_factory(self, options.realtime, raw=True)(
            options.clock_topic, self._on_clock, as_topic=itf.CLOCK, qos=itf.NEWEST_QOS)
        self.create_timer(options.period, self._tick)
        threading.Thread(target=self._read_stdin, name='supervisor-stdin', daemon=True).start()

    def _on_clock(self, data: bytes) -> None:
        try:  # raw CDR, as the nodes' hot path: no message object per step
            self.t_ns = max(self.t_ns, itf.RAW[itf.CLOCK].decode(data)[0])
        except itf.BadSample:
            pass  # not a Clock: the run's progress comes from the next one

    def _tick(self) -> None:
        lines = []
        if self.t_ns != self._said_ns:
            self._said_ns = self.t_ns
            lines.append(f'clock {self.t_ns}')
        matched = self.peers.count(itf.DIAGNOSTICS)
        if matched != self._matched:
            self._matched = matched
            lines.append(f'matched {matched}')
        if lines:
            try:
                print('\n'.join(lines), file=self._out, flush=True)
            except (BrokenPipeError, ValueError):
                self._stop()

    def _read_stdin(self) -> None:
        for line in self._in:
            if not line.strip():
                continue
            try:
                level, message, values = parse_request(line)
            except ValueError as exc:
                print(f'[{self.NODE_NAME}] ignored: {exc}', file=sys.stderr, flush=True)
                continue
            if not self.context.ok():
                break
            self.pub_diag.publish(itf.diagnostics_msg(
                max(self.t_ns, 0), itf.status_name(self.get_name(), itf.PROCESSES_TASK), level,
                message, values))
        self._stop()

    def _stop(self) -> None:
        if not self.done.done():
            self.done.set_result(True)


def main(args=None):
    """Entry point: ``python -m gear_hil.nodes.supervisor [--realtime] [--ros-args ...]``."""
    argv = list(sys.argv[1:] if args is None else args)
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []
    options = parse_options(argv[:len(argv) - len(ros_args)])

    def factory():
        return SupervisorNode(options)
    factory.NODE_NAME = SupervisorNode.NODE_NAME
    raise SystemExit(run_node(factory, ['supervisor', *ros_args]))


if __name__ == '__main__':
    main()
