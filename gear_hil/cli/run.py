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

"""``gear-hil run``: the distributed HIL (six processes over DDS), recorded; its RMS table.

``--part rig|controllers`` runs one side of it on each of two machines (docs/security.md,
"Running across machines").
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys

from gear_control.laws import law_summary
from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.base.cpus import layout, LAYOUTS
from gear_hil.base.errors import CommandLineError
from gear_hil.base.params import check_domain_id, from_mapping
from gear_hil.base.progress import progress_bar
from gear_hil.cli.api import (add_controller_options, add_run_options, add_runway_source,
                              config_from_args, law_from_args, new_output, require_ros,
                              runway_source, stability, summary_config)
from gear_hil.stack.fastdds import discovery_problem
from gear_hil.stack.run import PARTS

HELP = 'the distributed HIL: six processes over DDS (four with a centralised law), recorded'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil run`` to ``parser``."""
    add_run_options(parser)
    parser.add_argument('--mode', default='active', choices=['passive', 'active'])
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--realtime', action='store_true',
                        help='step on the wall clock (default: lockstep, deterministic)')
    parser.add_argument('--rate', type=float,
                        help='real-time step rate, Hz (sets --dt to 1/rate; default 1/dt)')
    parser.add_argument('--out', metavar='FILE.mcap|DIR',
                        help='recording to create: an .mcap file, or any other path a rosbag2 '
                        'bag folder (metadata.yaml and DIR_0.mcap, as ros2 bag record -o); '
                        'default bags/run-<time>.mcap; never overwritten')
    parser.add_argument('--rosout', action='store_true',
                        help="the nodes publish their logs on /rosout (ROS 2's "
                        '--enable-rosout-logs) and the recording holds them (default off: '
                        'logs go to the log files only)')
    parser.add_argument('--domain-id', type=int,
                        help='ROS_DOMAIN_ID for the run (default: a random free-standing one)')
    parser.add_argument('--timeout', type=float, help='give up after this many wall seconds')
    parser.add_argument('--scenario', metavar='FILE.yaml',
                        help='fault injection: topic faults (drop, delay, duplicate, corrupt, '
                        'freeze) and node faults (kill, restart) at given times (docs/faults.md)')
    parser.add_argument('--controller-timeout', type=float, metavar='S',
                        help='lockstep: wall seconds a step waits for every valve command '
                        '(default 2)')
    parser.add_argument('--cpu-layout', choices=list(LAYOUTS), default='none',
                        help='none (default): the kernel places the processes; split: the plant '
                        'and the controllers (three pid_node, or the central node) on one '
                        'CPU, the others on the rest')
    parser.add_argument('--cpu-dma-latency-us', type=int, default=-1, metavar='US',
                        help='a PM QoS wake-up latency for idle CPUs, held by the plant while it '
                        'runs (0: they poll; default -1: the system setting)')
    parser.add_argument('--on-controller-loss', choices=['fail', 'passive'],
                        help='lockstep, a controller timed out: fail the run (default) or go on '
                        'with that gear passive')
    parser.add_argument('--live', action='store_true',
                        help='stream the run to Foxglove over WebSocket while it runs '
                        '(ws://127.0.0.1:8765; docs/analysis.md, "Looking at a run")')
    parser.add_argument('--live-port', type=int, default=8765, metavar='N',
                        help='--live: TCP port of the WebSocket server (default 8765)')
    parser.add_argument('--live-host', default='127.0.0.1', metavar='ADDR',
                        help='--live: address to listen on (default 127.0.0.1, this machine '
                        'only; 0.0.0.0 opens it to the network, unauthenticated)')
    parser.add_argument('--part', choices=list(PARTS),
                        help='one side of a run across two machines, the same options on both: '
                        'rig (plant and runway) or controllers (the controllers and the '
                        'recorder); needs --domain-id or ROS_DOMAIN_ID, and the discovery of '
                        'docs/security.md in the environment')
    parser.add_argument('--no-controller-state', dest='controller_state', action='store_false',
                        help='the controllers do not publish /gear/<gear>/controller_state '
                        '(their publish_state) and it is not recorded: 3 messages less a step')
    add_runway_source(parser)
    add_controller_options(parser)


def check_live_port(host: str, port: int) -> None:
    """Raise CommandLineError unless a server could listen on ``host``:``port`` now."""
    import socket

    if not 1 <= port <= 65535:
        raise CommandLineError(f'--live-port: must be in 1..65535, got {port}')
    try:
        with socket.socket(socket.AF_INET6 if ':' in host else socket.AF_INET) as sock:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((host, port))
    except OSError as exc:
        raise CommandLineError(f'--live-port: cannot listen on {host}:{port} '
                               f'({exc.strerror or exc}); choose another port') from None


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D102 - argparse hook: bad options, one line
        raise CommandLineError(message)


def run_setup(args: argparse.Namespace) -> tuple[dict, dict]:
    """Return the run of ``gear-hil run``'s options, checked: run_distributed's arguments.

    Also the linearised loop's check (:func:`~gear_hil.cli.api.stability`). Bad input raises
    before anything is written or started; launch/gear_hil.launch.py uses the same (plan_of).
    """
    from gear_hil.contract.node_params import PlantNodeParams

    if args.rate is not None:
        if not args.rate > 0:
            raise CommandLineError(f'--rate: must be > 0, got {args.rate:g}')
        args.dt = 1.0 / args.rate
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')
    if args.part is not None:
        args.domain_id = part_domain(args)
    config, law = law_from_args(args, config_from_args(args, args.mode))
    loop = stability(config, law)  # the linearised loop, checked before anything starts
    scenario = None
    if args.scenario is not None:
        from gear_hil.stack.faults import run_problem, Scenario
        from gear_hil.stack.run import run_shape

        scenario = Scenario.from_yaml(args.scenario)  # a bad file: exit 2, nothing started
        problem = run_problem(scenario, *run_shape(config, law))
        if problem is not None:
            raise CommandLineError(f'--scenario: {problem}')
        last_s = (config.n_steps - 1) * config.dt_s  # the time of the run's last step
        late = [f for f in scenario.node_faults if f.at_s > last_s + 1e-9]
        if late:  # it would never happen: say so now rather than run without it
            raise CommandLineError(f'--scenario: {late[0].action} {late[0].node} at '
                                   f"{late[0].at_s:g} s is after the run's last step "
                                   f'({last_s:g} s)')
    if args.part == 'rig' and args.live:
        raise CommandLineError('--live: live_node runs on the controllers side, with the '
                               'recorder; give --live to --part controllers')
    live = None
    if args.live:
        check_live_port(args.live_host, args.live_port)
        live = (args.live_host, args.live_port)
    if args.part == 'rig' and args.out is not None:
        raise CommandLineError('--out: the recorder runs on the controllers side; give --out '
                               'to --part controllers')
    out = new_output(args.out, 'run') if args.part != 'rig' else Path(os.devnull)
    runway, source = runway_source(args, config)
    if runway is not None:
        runway.check_covers(config.n_steps)  # a profile too short fails here, not mid-run
    plant_options = {k: v for k, v in (('controller_timeout_s', args.controller_timeout),
                                       ('on_controller_loss', args.on_controller_loss))
                     if v is not None}
    # a bad value fails here, naming the flag's parameter
    from_mapping(PlantNodeParams, {**plant_options,
                                   'cpu_dma_latency_us': args.cpu_dma_latency_us})
    return {'config': config, 'out_path': out, 'realtime': args.realtime,
            'domain_id': args.domain_id, 'timeout_s': args.timeout,
            'profile': runway.profile if runway is not None else None,
            'runway_source': source, 'scenario': scenario, 'plant_options': plant_options,
            'cpu_layout': args.cpu_layout, 'cpu_dma_latency_us': args.cpu_dma_latency_us,
            'law': law, 'live': live, 'rosout': args.rosout, 'part': args.part,
            'controller_state': args.controller_state}, loop


def plan_of(argv: list[str]):
    """Return the :class:`~gear_hil.stack.run.RunPlan` of ``gear-hil run ARGV``, unstarted.

    What launch/gear_hil.launch.py starts: the same processes, parameters and remappings
    as ``gear-hil run`` with these options (its domain id and time limit aside).
    """
    from gear_hil.stack.run import plan_run

    parser = _Parser(prog='gear-hil run')
    add_arguments(parser)
    args = parser.parse_args(argv)
    for flag, given in (('--part', args.part), ('--scenario', args.scenario),
                        ('--live', args.live)):
        if given:  # each needs gear-hil run itself (a side's checks, the supervisor, the wait)
            raise CommandLineError(f'{flag}: not in a launch file; use gear-hil run')
    setup, _ = run_setup(args)
    for key in ('domain_id', 'timeout_s', 'part'):  # the launching shell's domain; no limit
        del setup[key]
    return plan_run(**setup)


def main(args: argparse.Namespace) -> int:
    """Run the distributed HIL; print the RMS table read back from the recording."""
    from gear_hil.analysis.signals import rms_table
    from gear_hil.stack.run import run_distributed

    require_ros()  # the six processes would each fail without it
    setup, loop = run_setup(args)
    config, out, law, source, live = (setup['config'], setup['out_path'], setup['law'],
                                      setup['runway_source'], setup['live'])
    if args.cpu_layout == 'split' and not layout(os.sched_getaffinity(0), 'split'):
        print('gear-hil run: --cpu-layout split needs two CPUs; this process has one, so '
              'nothing is pinned', file=sys.stderr)
    if live is not None:
        from gear_hil.contract.node_params import live_url

        url = live_url(*live)
        print(f'gear-hil run: live view on {url}: in Foxglove, Open connection > Foxglove '
              f'WebSocket > {url} (layout: config/layouts/gear_hil.foxglove.json)',
              file=sys.stderr)
    with progress_bar(f'run {config.mode}', args.quiet) as bar:
        outcome = run_distributed(**setup, progress=bar)
    failed = outcome.failures()
    for line in failed:
        print(line, file=sys.stderr)
    if outcome.live_exit:  # the run went on without its live view
        print(f'gear-hil run: live_node exited with code {outcome.live_exit} (log: '
              f'{outcome.log_dir / "live_node.log"}); the run went on without it', file=sys.stderr)
    if len(outcome.recordings) > 1:
        print('gear-hil run: the recorder was restarted; the run is in '
              + ', '.join(str(p) for p in outcome.recordings), file=sys.stderr)
    for topic, n in outcome.lost.items():
        print(f'gear-hil run: {topic}: {n} of {outcome.expected_steps} messages missing',
              file=sys.stderr)
    for topic, n in outcome.extra.items():
        print(f'gear-hil run: {topic}: {n} messages more than the {outcome.expected_steps} '
              'steps', file=sys.stderr)
    if outcome.timed_out and not outcome.plant_finished:
        print('gear-hil run: timed out before the plant finished its steps; every process '
              f'stopped (logs: {outcome.log_dir})', file=sys.stderr)
    if outcome.interrupted:
        print(f'gear-hil run: interrupted; every process stopped (logs: {outcome.log_dir})',
              file=sys.stderr)
    if args.part == 'rig':
        return rig_summary(args, outcome, config.n_steps)
    if outcome.counts and not outcome.lost and outcome.plant_finished:
        try:
            rms = rms_table(out, config.settle_s)
        except ValueError as exc:  # real time: a topic short of the settled part
            print(f'gear-hil run: no statistics from {out}: {exc}', file=sys.stderr)
            return 1
        if args.json:
            print(json.dumps({'rms': rms, 'units': {k: u for k, _, u in ROWS},
                              'recording': str(out), 'counts': outcome.counts,
                              'recordings': [str(p) for p in outcome.recordings],
                              'events': [{'node': e.name, 'event': e.kind, 't_s': e.t_s,
                                          'code': e.code, 'detail': e.detail}
                                         for e in outcome.events],
                              'log_dir': str(outcome.log_dir),
                              'config': {**summary_config(config), **law_summary(law),
                                         'runway_source': source},
                              'stability': loop}, indent=2))
        else:
            print(f'recorded {out}: {sum(outcome.counts.values())} messages '
                  f'(logs: {outcome.log_dir})')
            for key, label, unit in ROWS:
                print(f'  {label:<28} {_get(rms, key):12.6g} {unit}')
            if config.mode == 'active':
                print(loop.get('summary') or loop['reason'])
    return 0 if outcome.ok else 1


def part_domain(args: argparse.Namespace) -> int:
    """Return the domain of one side of a run across machines; check its discovery first.

    Both sides must name the same domain: ``--domain-id``, else ``ROS_DOMAIN_ID``. A fault
    scenario needs every process in one ``gear-hil run``.
    """
    if args.scenario is not None:
        raise CommandLineError('--scenario: not with --part; node faults need every process '
                               'in one gear-hil run')
    problem = discovery_problem(dict(os.environ))
    if problem is not None:
        raise CommandLineError(f'--part: {problem}')
    if args.domain_id is not None:
        return args.domain_id
    value = os.environ.get('ROS_DOMAIN_ID', '').strip()
    if not value:
        raise CommandLineError('--part: give --domain-id (or ROS_DOMAIN_ID), the same on both '
                               'machines')
    if not value.isdigit():
        raise CommandLineError(f'ROS_DOMAIN_ID: must be an integer, got {value!r}')
    return check_domain_id(int(value))


def rig_summary(args: argparse.Namespace, outcome, n_steps: int) -> int:
    """Print what the rig PC's side did (the recording is on the other machine)."""
    if args.json:
        print(json.dumps({'part': 'rig', 'plant_finished': outcome.plant_finished,
                          'steps': n_steps, 'exit_codes': outcome.exit_codes,
                          'log_dir': str(outcome.log_dir)}, indent=2))
    elif outcome.plant_finished:
        print(f'rig side: the plant ran its {n_steps} steps (logs: {outcome.log_dir})')
    return 0 if outcome.ok else 1
