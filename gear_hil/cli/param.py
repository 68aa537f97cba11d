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

"""``gear-hil param list|get|set NODE [NAME [VALUE] ...]``: a running node's parameters.

What ``ros2 param`` does, through rclpy's parameter client (:mod:`gear_hil.nodes.param_client`;
ros2cli is not on PyPI): ``list`` names the node's parameters (``--writable``: only those
that can change while it runs, a controller's live gains), ``get`` prints one, ``set``
sets one or several (``NAME VALUE [NAME VALUE ...]``, each VALUE parsed as ``ros2 param
set`` parses it, a YAML value) in one request: several are one atomic change, all taken or
none (``ros2 param set`` sets one at a time; ``ros2 param load`` sets a file's one by
one, not atomically). A negative VALUE with an exponent (``-1e-3``) needs ``--`` before
the names and values, as for any argparse command (``-1`` and ``-0.5`` do not). Exit 2
with one line when the node is not found, the parameter is unknown or read-only, a value
cannot be a parameter's, or the node refuses the values (its reason).
"""

from __future__ import annotations

import argparse
import math

from gear_hil.base.errors import CommandLineError
from gear_hil.base.params import check_domain_id

HELP = "list, get or set a running node's parameters (as ros2 param)"

#: What each verb takes besides NODE.
_USAGE = {'list': 'NODE', 'get': 'NODE NAME', 'set': 'NODE NAME VALUE [NAME VALUE ...]'}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil param`` to ``p``."""
    p.add_argument('verb', choices=tuple(_USAGE), help='list, get or set')
    p.add_argument('node', metavar='NODE', help='the node, e.g. pid_left_main')
    p.add_argument('rest', metavar='NAME [VALUE]', nargs='*',
                   help='get: the parameter; set: NAME VALUE pairs, set at once (all or '
                   'none); put -- before them for a value such as -1e-3')
    p.add_argument('--domain-id', type=int, metavar='N',
                   help='ROS domain of the node (default: ROS_DOMAIN_ID, else 0)')
    p.add_argument('--timeout', type=float, default=5.0, metavar='S',
                   help='wait up to S s for the node and its answers (default 5)')
    p.add_argument('--writable', action='store_true',
                   help='list: only the parameters that can change while the node runs')


def main(args: argparse.Namespace) -> int:
    """Run the verb; print its lines; 0 on success."""
    given = list(args.rest)
    n = len(given)
    if not {'list': n == 0, 'get': n == 1, 'set': n and n % 2 == 0}[args.verb]:
        raise CommandLineError(f'param {args.verb} takes {_USAGE[args.verb]}')
    names = given[::2] if args.verb == 'set' else []
    twice = [name for i, name in enumerate(names) if name in names[:i]]
    if twice:
        raise CommandLineError(f'param set: {twice[0]} given twice')
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')  # as gear-hil run
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise CommandLineError(f'--timeout: must be > 0, got {args.timeout:g}')
    from gear_hil.nodes.param_client import param

    for line in param(args.verb, args.node, given, args.domain_id, args.timeout,
                      args.writable):
        print(line)
    return 0
