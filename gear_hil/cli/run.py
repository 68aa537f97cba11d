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

"""``gear-hil run``: the distributed HIL (six processes over DDS), recorded; its RMS table."""

from __future__ import annotations

import argparse
import json
import os
import sys

from gear_control.laws import law_summary
from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.base.cpus import layout, LAYOUTS
from gear_hil.base.errors import CommandLineError
from gear_hil.base.params import check_domain_id, from_mapping
from gear_hil.base.progress import progress_bar
from gear_hil.cli.api import (add_controller_options, add_run_options, add_runway_source,
                              config_from_args, law_from_args, new_output,
                              runway_source, stability, summary_config)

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
    parser.add_argument('--out', metavar='FILE.mcap',
                        help='recording to create (default bags/run-<time>.mcap; '
                        'never overwritten)')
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
    parser.add_argument('--no-controller-state', dest='controller_state', action='store_false',
                        help='the controllers do not publish /gear/<gear>/controller_state '
                        '(their publish_state) and it is not recorded: 3 messages less a step')
    add_runway_source(parser)
    add_controller_options(parser)


def main(args: argparse.Namespace) -> int:
    """Run the distributed HIL; print the RMS table read back from the recording."""
    from gear_hil.analysis.signals import rms_table
    from gear_hil.contract.node_params import PlantNodeParams
    from gear_hil.stack.run import run_distributed

    if args.rate is not None:
        if not args.rate > 0:
            raise CommandLineError(f'--rate: must be > 0, got {args.rate:g}')
        args.dt = 1.0 / args.rate
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')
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
    out = new_output(args.out, 'run')
    runway, source = runway_source(args, config)
    if runway is not None:
        runway.check_covers(config.n_steps)  # a profile too short fails here, not mid-run
    plant_options = {k: v for k, v in (('controller_timeout_s', args.controller_timeout),
                                       ('on_controller_loss', args.on_controller_loss))
                     if v is not None}
    # a bad value fails here, naming the flag's parameter
    from_mapping(PlantNodeParams, {**plant_options,
                                   'cpu_dma_latency_us': args.cpu_dma_latency_us})
    if args.cpu_layout == 'split' and not layout(os.sched_getaffinity(0), 'split'):
        print('gear-hil run: --cpu-layout split needs two CPUs; this process has one, so '
              'nothing is pinned', file=sys.stderr)
    with progress_bar(f'run {config.mode}', args.quiet) as bar:
        outcome = run_distributed(config, out, realtime=args.realtime, domain_id=args.domain_id,
                                  timeout_s=args.timeout, progress=bar,
                                  profile=runway.profile if runway is not None else None,
                                  runway_source=source, scenario=scenario,
                                  plant_options=plant_options, cpu_layout=args.cpu_layout,
                                  cpu_dma_latency_us=args.cpu_dma_latency_us, law=law,
                                  controller_state=args.controller_state)
    failed = outcome.failures()
    for line in failed:
        print(line, file=sys.stderr)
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
    if outcome.counts and not outcome.lost and outcome.plant_finished:
        rms = rms_table(out, config.settle_s)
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
