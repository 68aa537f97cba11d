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

"""``gear-hil replay RUN.mcap [--topics T ...]``: :mod:`gear_hil.nodes.replay` of a recording."""

from __future__ import annotations

import argparse

from gear_hil.base.errors import CommandLineError
from gear_hil.base.params import check_domain_id
from gear_hil.nodes.replay import replay_recording

HELP = 'republish recorded topics with their original timing'


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil replay`` to ``p``."""
    p.add_argument('run', metavar='RUN', help='a recording: an .mcap file or a rosbag2 bag '
                   'folder of one')
    p.add_argument('--topics', nargs='+', metavar='T',
                   help='topics to replay (default: every recorded topic with messages)')
    p.add_argument('--speed', type=float, default=1.0, metavar='X',
                   help='time scale: 2 plays twice as fast (default 1)')
    p.add_argument('--domain-id', type=int, metavar='N',
                   help='ROS domain to publish on (default: ROS_DOMAIN_ID, else 0)')
    p.add_argument('--wait', type=float, default=10.0, metavar='S',
                   help='wait up to S s for a subscriber on every topic first (default 10; '
                   '0: start at once)')
    p.add_argument('--loop', action='store_true', help='start again at the end, until Ctrl-C')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def main(args: argparse.Namespace) -> int:
    """Republish the recording; 0 when every message was sent."""
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')  # as gear-hil run
    if not args.wait >= 0:
        raise CommandLineError(f'--wait: must be >= 0, got {args.wait:g}')
    return replay_recording(args.run, args.topics, args.speed, args.domain_id, args.wait,
                            args.loop, args.quiet)
