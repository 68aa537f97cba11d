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

"""``gear-hil conformance --plant "COMMAND"``: the kit of :mod:`gear_hil.stack.conformance_run`.

Exit 0: every check passed; 1: any failed (or a controller exited by itself, as a law that
needs the IMU does on a bridge without one); 2: bad input.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import shlex
import shutil

from gear_hil.base.errors import CommandLineError, ParameterError
from gear_hil.base.params import check_domain_id, from_mapping
from gear_hil.base.progress import progress_bar
from gear_hil.cli.api import add_controller_options, law_from_args, require_ros
from gear_hil.stack.conformance_run import document, run_kit, text

HELP = ('check a plant or hardware bridge against the interface contract, with the real '
        'controllers')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil conformance`` to ``p``."""
    p.add_argument('--plant', required=True, metavar='COMMAND',
                   help='command starting the plant under test (quoted; shlex-split)')
    p.add_argument('--duration', type=float, default=6.0, metavar='S',
                   help='plant time observed, s (default 6; the phases need 4.5)')
    p.add_argument('--rate', type=float, default=100.0, metavar='HZ',
                   help="the plant's step rate 1/dt; the controllers run at it (default 100)")
    p.add_argument('--gear', default='left_main', choices=['nose', 'left_main', 'right_main'],
                   help='the gear the kit overrides and withholds (default left_main)')
    p.add_argument('--step', type=float, default=0.0005, metavar='M',
                   help='spool displacement of the valve steps, m (default 0.0005)')
    p.add_argument('--response-time', type=float, default=0.1, metavar='S',
                   help='limit for the effort to follow a valve step, s (default 0.1)')
    p.add_argument('--fallback-time', type=float, default=0.1, metavar='S',
                   help='limit for the effort to reach ~0 N once commands stop, s '
                   '(default 0.1)')
    p.add_argument('--startup-timeout', type=float, default=30.0, metavar='S',
                   help='wall time allowed for the first strut sample, s (default 30)')
    p.add_argument('--lifecycle', default='', metavar='NODE',
                   help='the plant is a managed (lifecycle) node of this name: the kit '
                   'configures and activates it through its change_state service (as '
                   '"ros2 lifecycle set NODE configure", then activate)')
    p.add_argument('--domain-id', type=int, metavar='N',
                   help='ROS domain of the test (default: a random free-looking one, 1-101)')
    p.add_argument('--json', action='store_true', help='print the report as one JSON object')
    p.add_argument('--out', metavar='REPORT',
                   help='also write the report to this new file (JSON if it ends in .json, '
                   'else the table); never overwritten')
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    add_controller_options(p)


def plant_argv(command: str) -> list[str]:
    """Split COMMAND and check that its program exists; raise CommandLineError otherwise."""
    try:
        argv = shlex.split(command)
    except ValueError as exc:
        raise CommandLineError(f'--plant: cannot split {command!r}: {exc}') from None
    if not argv:
        raise CommandLineError('--plant: empty command')
    exe = argv[0]
    found = shutil.which(exe) if os.sep not in exe else (
        exe if os.path.isfile(exe) and os.access(exe, os.X_OK) else None)
    if found is None:
        raise CommandLineError(f'--plant: command not found: {exe}')
    return argv


def plan_of(args: argparse.Namespace):
    """Build the kit's Plan from the options; a bad value names its flag."""
    from gear_hil.contract.conformance_plan import Plan

    flags = {'duration_s': '--duration', 'rate_hz': '--rate', 'step_m': '--step',
             'limits.response_time_s': '--response-time',
             'limits.fallback_time_s': '--fallback-time'}
    try:
        return from_mapping(Plan, {
            'duration_s': args.duration, 'rate_hz': args.rate, 'gear': args.gear,
            'step_m': args.step, 'limits': {'response_time_s': args.response_time,
                                            'fallback_time_s': args.fallback_time}})
    except ParameterError as exc:
        raise CommandLineError(f'{flags.get(exc.field, exc.field)}: {exc.reason}') from None


def controller_parameters(args: argparse.Namespace, dt_s: float) -> dict:
    """Return the kit's three controllers' ROS parameters: ``--controller`` at ``dt_s``.

    They are what ``gear-hil run`` gives its controllers (gear_hil.stack.run), in real time:
    three ``pid_<gear>``, or one ``central_controller`` for a centralised law.
    """
    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.run import controller_names, node_parameters

    config, law = law_from_args(args, SimConfig(dt_s=dt_s))
    files = node_parameters(config, True, Path('unused.mcap'), {}, law=law)
    return {name: files[name] for name in controller_names(files)}


def main(args: argparse.Namespace) -> int:
    """Run the kit against ``--plant``; print the report; 0 pass, 1 fail."""
    require_ros()  # the controllers and the recorder are ROS 2 nodes
    argv = plant_argv(args.plant)
    plan = plan_of(args)
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')  # as gear-hil run
    if not (args.startup_timeout > 0):
        raise CommandLineError(f'--startup-timeout: must be > 0, got {args.startup_timeout:g}')
    out = Path(args.out) if args.out else None
    if out is not None and (out.exists() or not out.parent.is_dir()):
        raise CommandLineError(f'--out: {out} ' + ('exists; reports are never overwritten'
                                                   if out.exists()
                                                   else 'is in no existing folder'))
    from gear_hil.contract.node_params import check_node_name

    try:
        check_node_name(args.lifecycle)
    except ValueError as exc:
        raise CommandLineError(f'--lifecycle: {exc}') from None
    controllers = controller_parameters(args, plan.dt_s)
    with progress_bar('conformance', args.quiet) as bar:
        outcome = run_kit(plan, argv, args.domain_id, args.startup_timeout, bar, controllers,
                          args.lifecycle)
    body = (json.dumps(document(outcome, args.plant), indent=2) if args.json
            else text(outcome, args.plant))
    print(body)
    if out is not None:
        content = (json.dumps(document(outcome, args.plant), indent=2)
                   if out.suffix == '.json' else text(outcome, args.plant))
        try:
            with open(out, 'x', encoding='utf-8') as fh:
                fh.write(content + '\n')
        except FileExistsError:
            raise CommandLineError(f'--out: {out} exists; reports are never overwritten'
                                   ) from None
    return 0 if outcome.passed else 1
