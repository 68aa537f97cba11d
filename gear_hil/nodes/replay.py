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

"""``gear-hil replay RUN.mcap [--topics T ...]``: republish a recording with its timing.

The messages of the chosen topics (default: every recorded topic with messages) are
published as their recorded CDR bytes, with the contract QoS, at their original log-time
spacing paced on the monotonic clock (``--speed`` scales it; late messages are sent late,
never skipped). Uses: a recording's ``/runway/excitation`` drives a rig, or its
``/gear/<gear>/strut`` topics drive the controllers open loop. The replay waits (``--wait``)
for a subscriber on every replayed topic before it starts. Discovery stays on localhost
unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise (docs/hardware.md).
"""

from __future__ import annotations

import os
import sys
import time


def load_schedule(path: str, topics, speed: float):
    """Read ``path`` and return (Schedule, recording); GearHilError on a bad file or topic."""
    from gear_hil.bag.reader import read_run
    from gear_hil.bag.replay import build_schedule, check_speed, select_topics
    from gear_hil.base.errors import RecordingFormatError

    check_speed(speed)
    if not os.path.exists(path):
        raise RecordingFormatError(f'{path}: no such file or directory')
    try:
        rec = read_run(path)
    except OSError as exc:
        raise RecordingFormatError(f'{path}: cannot read: {exc.strerror or exc}') from None
    chosen = select_topics(rec.counts, topics)
    for t in chosen:
        if not rec[t].type_name or rec[t].message_encoding != 'cdr':
            raise RecordingFormatError(f'{path}: {t} has no ROS 2 message type or is not CDR '
                                       f'(encoding {rec[t].message_encoding!r})')
    for t in chosen:
        message_class(rec[t].type_name)
    schedule = build_schedule({t: rec[t].log_time_ns for t in chosen},
                              {t: rec[t].data for t in chosen},
                              {t: rec[t].type_name for t in chosen}, chosen, speed)
    return schedule, rec


def message_class(type_name: str):
    """Return the Python class of ``pkg/msg/Name``; RecordingFormatError if not installed."""
    import importlib

    from gear_hil.bag.definitions import normalize_type_name
    from gear_hil.base.errors import GearHilError, RecordingFormatError

    try:
        pkg, ns, name = normalize_type_name(type_name).split('/')
        return getattr(importlib.import_module(f'{pkg}.{ns}'), name)
    except (AttributeError, ImportError, ValueError, GearHilError):
        raise RecordingFormatError(f'message type {type_name!r} is not installed') from None


def _publishers(node, schedule, peers):
    from gear_hil.contract import messages as itf

    return {topic: node.create_publisher(message_class(type_name), topic,
                                         itf.topic_qos(topic, True),
                                         event_callbacks=peers.publisher_events(topic))
            for topic, type_name in schedule.types.items()}


def _wait_for_subscribers(node, peers, wait_s: float) -> list[str]:
    """Wait until ``peers`` held (every publisher matched), at most ``wait_s``; the unmatched."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=node.context)  # for the matched events
    executor.add_node(node)
    try:
        peers.wait(executor, wait_s)
    finally:
        executor.remove_node(node)
        executor.shutdown()
    return peers.missing()


def play(schedule, pubs, progress=None) -> float:
    """Publish every message at its offset on the monotonic clock; return the worst delay (s)."""
    start = time.monotonic()
    i, n, worst = 0, len(schedule), 0.0
    pub_of = [pubs[t] for t in schedule.topics]
    while i < n:
        elapsed = time.monotonic() - start
        j = schedule.due(i, elapsed)
        for k in range(i, j):
            pub_of[k].publish(schedule.data[k])
        if j > i:
            worst = max(worst, elapsed - float(schedule.offsets_s[j - 1]))
            if progress is not None:
                progress(j, n)
        i = j
        if i < n:
            time.sleep(min(max(float(schedule.offsets_s[i]) - (time.monotonic() - start),
                               0.0), 0.05))
    return worst


def replay_recording(path: str, topics, speed: float, domain_id: int | None, wait_s: float,
                     loop: bool, quiet: bool) -> int:
    """Republish the recording ``path``; 0 when every message was sent.

    ``topics`` None replays every recorded topic with messages; ``domain_id`` (checked
    already) replaces ROS_DOMAIN_ID; ``wait_s`` >= 0 (0: start at once); ``loop``: again
    until Ctrl-C; ``quiet``: no progress bar. A bad file, topic or speed, or ROS refusing
    to start, raises a GearHilError (CommandLineError, ParameterError, RecordingError).
    """
    from gear_hil.base.errors import CommandLineError, ParameterError
    from gear_hil.base.progress import progress_bar
    from gear_hil.nodes.peers import PeerGate
    from gear_hil.nodes.runner import (rcl_message, check_startup, default_to_localhost, lean,
                                       wait_for_acks)
    from gear_hil.stack.processes import restore_handlers, terminate_as_interrupt
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    if domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    try:
        check_startup([])  # ROS_DOMAIN_ID, which rcl would refuse with a traceback
    except ParameterError as exc:
        raise CommandLineError(str(exc)) from None
    schedule, _ = load_schedule(path, topics, speed)
    default_to_localhost()

    ctx = rclpy.Context()
    # Python's own SIGINT handling (KeyboardInterrupt: the CLI's exit 130), not rclpy's,
    # which would only shut the context down; SIGTERM and SIGHUP do the same.
    try:
        rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    except _rclpy.RCLError as exc:  # e.g. ROS_SECURITY_ENABLE without a usable keystore
        raise CommandLineError(f'cannot start ROS: {rcl_message(exc)}') from None
    previous = terminate_as_interrupt()
    node = None
    try:
        try:
            node = Node('replay', context=ctx, **lean({}))
        except _rclpy.RCLError as exc:
            raise CommandLineError(f'cannot start ROS: {rcl_message(exc)}') from None
        peers = PeerGate(node, hold_s=0.5)  # each publisher matched for 0.5 s
        pubs = _publishers(node, schedule, peers)
        missing = _wait_for_subscribers(node, peers, wait_s) if wait_s > 0 else []
        if missing:
            print(f'gear-hil replay: no subscriber on {", ".join(missing)} after '
                  f'{wait_s:g} s; replaying anyway', file=sys.stderr)
        with progress_bar('replay', quiet) as bar:
            while True:
                worst = play(schedule, pubs, bar)
                if not loop:
                    break
        wait_for_acks(node, list(pubs.values()), 5.0)
        print(f'replayed {len(schedule)} messages on {len(pubs)} topics '
              f'({schedule.duration_s:.3f} s at speed {speed:g}); worst delay '
              f'{1e3 * worst:.1f} ms')
        return 0
    finally:
        restore_handlers(previous)
        if node is not None:
            node.destroy_node()
        ctx.try_shutdown()
