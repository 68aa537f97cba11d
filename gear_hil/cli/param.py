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

"""``gear-hil param list|get|set NODE [NAME [VALUE]]``: a running node's parameters.

What ``ros2 param`` does, through rclpy's parameter client (:mod:`gear_hil.nodes.param_client`;
ros2cli is not on PyPI): ``list`` names the node's parameters (``--writable``: only those
that can change while it runs, a controller's live gains), ``get`` prints one, ``set``
sets one (VALUE parsed as ``ros2 param set`` parses it, a YAML value). Exit 2 with one
line when the node is not found, the parameter is unknown or read-only, or the node
refuses the value (its reason).
"""

from __future__ import annotations

import argparse
import math

from gear_hil.base.errors import CommandLineError
from gear_hil.base.params import check_domain_id

HELP = "list, get or set a running node's parameters (as ros2 param)"

#: The positional arguments each verb takes besides NODE.
_ARITY = {'list': 0, 'get': 1, 'set': 2}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil param`` to ``p``."""
    p.add_argument('verb', choices=tuple(_ARITY), help='list, get or set')
    p.add_argument('node', metavar='NODE', help='the node, e.g. pid_left_main')
    p.add_argument('name', metavar='NAME', nargs='?', help='the parameter (get, set)')
    p.add_argument('value', metavar='VALUE', nargs='?', help='its new value (set)')
    p.add_argument('--domain-id', type=int, metavar='N',
                   help='ROS domain of the node (default: ROS_DOMAIN_ID, else 0)')
    p.add_argument('--timeout', type=float, default=5.0, metavar='S',
                   help='wait up to S s for the node and its answers (default 5)')
    p.add_argument('--writable', action='store_true',
                   help='list: only the parameters that can change while the node runs')


def main(args: argparse.Namespace) -> int:
    """Run the verb; print its lines; 0 on success."""
    given = [a for a in (args.name, args.value) if a is not None]
    if len(given) != _ARITY[args.verb]:
        usage = {'list': 'NODE', 'get': 'NODE NAME', 'set': 'NODE NAME VALUE'}[args.verb]
        raise CommandLineError(f'param {args.verb} takes {usage}')
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')  # as gear-hil run
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise CommandLineError(f'--timeout: must be > 0, got {args.timeout:g}')
    from gear_hil.nodes.param_client import param

    for line in param(args.verb, args.node, args.name, args.value, args.domain_id,
                      args.timeout, args.writable):
        print(line)
    return 0
