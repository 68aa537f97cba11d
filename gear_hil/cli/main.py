"""The ``gear-hil`` command line: simulate, demo and bench.

Bad input exits with code 2 and one line on stderr that names the problem.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys
import time
from typing import Sequence

from gear_hil import __version__
from gear_hil.base.cpus import LAYOUTS, layout
from gear_hil.analysis import paper as paper_cmd
from gear_hil.analysis import report
from gear_hil.cli import tune as tune_cmd
from gear_hil.cli import analyze as analyze_cmd
from gear_hil.bag import recover as recover_cmd
from gear_hil.stack import conformance_run as conformance_cmd
from gear_hil.nodes import replay as replay_cmd
from gear_hil.base.errors import CommandLineError, GearHilError, ParameterError
from gear_hil.base.params import check_domain_id, from_mapping, load_sections
from gear_hil.base.progress import progress_bar
from gear_hil.analysis.rows import ROWS, get as _get
from gear_hil.sim.simulate import SimConfig, SimResult, simulate
from runway_gen.errors import RunwayError

EXIT_BAD_INPUT = 2

#: Config field -> the command-line flag that sets it, for error messages.
FLAGS = {
    'runway.grade': '--grade', 'runway.speed_m_per_s': '--speed', 'duration_s': '--duration',
    'dt_s': '--dt', 'runway.seed': '--seed', 'mode': '--mode', 'runway.tracks': '--tracks',
    'runway.coherence': '--coherence', 'runway.sigma_m': '--sigma',
    'runway.alpha_rad_per_m': '--alpha', 'settle_s': '--settle',
    'controller_timeout_s': '--controller-timeout', 'on_controller_loss': '--on-controller-loss',
    'cpu_dma_latency_us': '--cpu-dma-latency-us',
}


#: A command-line usage error (one line, exit 2). One class, in gear_hil.base.errors, so that
#: it is the same under ``python -m gear_hil.cli.main`` (``__main__``) as for every command.
UsageError = CommandLineError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D102 - argparse hook
        raise UsageError(message)


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument('--grade', choices=['A', 'B', 'C', 'D', 'E', 'custom'],
                   help='runway roughness grade of Table 1 (default D); custom needs --sigma')
    p.add_argument('--sigma', type=float, help='custom roughness sigma, m (with --grade custom)')
    p.add_argument('--alpha', type=float, help='shaping-filter alpha, rad/m (default 0.127)')
    p.add_argument('--speed', type=float, help='taxi speed V, m/s (default 18)')
    p.add_argument('--duration', type=float, default=30.0, help='simulated time, s (default 30)')
    p.add_argument('--settle', type=float, default=5.0,
                   help='initial time left out of the statistics, s (default 5)')
    p.add_argument('--dt', type=float, default=0.001, help='step, s (default 0.001)')
    p.add_argument('--seed', type=int, help='runway random seed (default 0)')
    p.add_argument('--tracks', choices=['independent', 'delayed'],
                   help='three independent tracks, or mains on the nose track (a+b)/V later')
    p.add_argument('--coherence', type=float,
                   help='left/right main-track coherence, 0..1 (default 0)')
    p.add_argument('--params', metavar='FILE',
                   help='YAML with airframe / actuator / controller / runway sections')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def _add_runway_source(p: argparse.ArgumentParser) -> None:
    source = p.add_mutually_exclusive_group()
    source.add_argument('--profile', metavar='FILE.csv',
                        help='measured runway: distance_m plus elevation_m or nose_m, '
                        'left_main_m, right_main_m columns (replaces the random runway)')
    source.add_argument('--bump', metavar='H,L,X0',
                        help='a 1-cos bump of height H and length L starting at X0 (m) on '
                        'every track (replaces the random runway)')


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``gear-hil``."""
    parser = _Parser(prog='gear-hil', description='Active landing-gear HIL tools.')
    parser.add_argument('--version', action='version', version=f'gear-hil {__version__}')
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    sim = sub.add_parser('simulate', help='offline simulation, prints the RMS table')
    _add_run_options(sim)
    sim.add_argument('--mode', default='active', choices=['passive', 'active'])
    sim.add_argument('--json', action='store_true', help='print one JSON object')
    sim.add_argument('--out', metavar='FILE.mcap',
                     help='also write the run as the DDS recorder would (never overwrites)')
    _add_runway_source(sim)
    run = sub.add_parser('run', help='the distributed HIL: six processes over DDS, recorded')
    _add_run_options(run)
    run.add_argument('--mode', default='active', choices=['passive', 'active'])
    run.add_argument('--json', action='store_true', help='print one JSON object')
    run.add_argument('--realtime', action='store_true',
                     help='step on the wall clock (default: lockstep, deterministic)')
    run.add_argument('--rate', type=float,
                     help='real-time step rate, Hz (sets --dt to 1/rate; default 1/dt)')
    run.add_argument('--out', metavar='FILE.mcap',
                     help='recording to create (default bags/run-<time>.mcap; never overwritten)')
    run.add_argument('--domain-id', type=int,
                     help='ROS_DOMAIN_ID for the run (default: a random free-standing one)')
    run.add_argument('--timeout', type=float, help='give up after this many wall seconds')
    run.add_argument('--scenario', metavar='FILE.yaml',
                     help='fault injection: topic faults (drop, delay, duplicate, corrupt, '
                     'freeze) and node faults (kill, restart) at given times (docs/faults.md)')
    run.add_argument('--controller-timeout', type=float, metavar='S',
                     help='lockstep: wall seconds a step waits for every valve command '
                     '(default 2)')
    run.add_argument('--cpu-layout', choices=list(LAYOUTS), default='none',
                     help='none (default): the kernel places the processes; split: the plant '
                     'and the three pid_nodes on one CPU, the others on the rest')
    run.add_argument('--cpu-dma-latency-us', type=int, default=-1, metavar='US',
                     help='a PM QoS wake-up latency for idle CPUs, held by the plant while it '
                     'runs (0: they poll; default -1: the system setting)')
    run.add_argument('--on-controller-loss', choices=['fail', 'passive'],
                     help='lockstep, a controller timed out: fail the run (default) or go on '
                     'with that gear passive')
    _add_runway_source(run)
    demo = sub.add_parser('demo', help='grade D at 18 m/s, passive then active, vs the paper')
    _add_run_options(demo)
    demo.add_argument('--seeds', type=int, default=1,
                      help='run this many seeds (seed, seed+1, ...) and show mean +/- sd')
    bench = sub.add_parser('bench', help='measure plant steps per second')
    bench.add_argument('--steps', type=int, default=200_000, help='steps per measurement')
    bench.add_argument('--batch', type=int, default=1000, help='seeds in the batched run')
    bench.add_argument('--offline-only', action='store_true', help='skip the DDS measurements')
    bench.add_argument('--lockstep-seconds', type=float, default=10.0,
                       help='simulated seconds of the lockstep run (default 10)')
    bench.add_argument('--realtime-seconds', type=float, default=60.0,
                       help='length of the 500 Hz real-time run, s (0 skips it; default 60)')
    bench.add_argument('--analysis', metavar='FILE.mcap',
                       help='instead: time loading and analysing this recording')
    report.add_parser(sub)
    paper_cmd.add_parser(sub)
    tune_cmd.add_parser(sub)
    analyze_cmd.add_parser(sub)
    recover_cmd.add_parser(sub)
    conformance_cmd.add_parser(sub)
    replay_cmd.add_parser(sub)
    return parser


def config_from_args(args: argparse.Namespace, mode: str) -> SimConfig:
    """Build the validated run configuration from parsed options."""
    data = load_sections(args.params, ('airframe', 'actuator', 'controller', 'runway'))
    runway = dict(data.get('runway') or {})
    flags = {'grade': args.grade, 'speed_m_per_s': args.speed, 'seed': args.seed,
             'tracks': args.tracks, 'coherence': args.coherence, 'sigma_m': args.sigma,
             'alpha_rad_per_m': args.alpha}
    runway.update({k: v for k, v in flags.items() if v is not None})  # flags win over the file
    plant = {k: data[k] for k in ('airframe', 'actuator') if k in data}
    mapping = {'plant': plant, 'runway': runway, 'mode': mode, 'dt_s': args.dt,
               'duration_s': args.duration, 'settle_s': args.settle}
    if 'controller' in data:
        mapping['controller'] = data['controller']
    return from_mapping(SimConfig, mapping)


def summary_config(config: SimConfig) -> dict:
    """Return the configuration as reported in JSON output."""
    return {**config.to_dict(), 'n_steps': config.n_steps, 'settle_steps': config.settle_steps}


def summary(config: SimConfig, result: SimResult) -> dict:
    """Return the JSON document of one run: RMS table and configuration."""
    return {'rms': result.rms(), 'units': {k: u for k, _, u in ROWS},
            'config': summary_config(config)}


def _new_output(path: str | None, stem: str) -> Path:
    if path is None:
        path = Path('bags') / f'{stem}-{time.strftime("%Y%m%d-%H%M%S")}.mcap'
    path = Path(path)
    if path.exists():
        raise UsageError(f'--out: {path} exists; recordings are never overwritten')
    if not path.parent.is_dir():
        raise UsageError(f'--out: directory {path.parent} does not exist')
    return path


def runway_source(args: argparse.Namespace, config: SimConfig):
    """Return (runway source or None, its description) from --profile / --bump."""
    from runway_gen import Profile, ProfileRunway, bump_profile

    speed, dt = config.runway.speed_m_per_s, config.dt_s
    wheelbase = config.plant.airframe.wheelbase_m
    if args.profile:
        profile = Profile.from_csv(args.profile)
        return ProfileRunway(profile, speed, dt, wheelbase), {'profile_csv': args.profile}
    if args.bump:
        try:
            height, length, start = (float(v) for v in args.bump.split(','))
        except ValueError:
            raise UsageError(f'--bump: expected H,L,X0 in metres, got {args.bump!r}') from None
        end = max(start + length, speed * (config.duration_s + 2 * dt))
        profile = bump_profile(height, length, start, end_m=end)
        return ProfileRunway(profile, speed, dt, wheelbase), {
            'bump': {'height_m': height, 'length_m': length, 'start_m': start}}
    return None, {'random': config.runway.grade}


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run one offline simulation and print its RMS table."""
    config = config_from_args(args, args.mode)
    out = _new_output(args.out, 'simulate') if args.out else None
    runway, source = runway_source(args, config)
    with progress_bar(f'simulate {config.mode}', args.quiet) as bar:
        result = simulate(config, keep=out is not None, progress=bar, runway=runway)
    if out is not None:
        from gear_hil.nodes.export import write_offline_mcap
        write_offline_mcap(out, config, result)
        print(f'wrote {out}', file=sys.stderr)
    if args.json:
        doc = summary(config, result)
        doc['config']['runway_source'] = source
        print(json.dumps(doc, indent=2))
        return 0
    rms = result.rms()
    rp = config.runway
    print(f'grade {rp.grade}, {rp.speed_m_per_s:g} m/s, {config.mode}, seed {rp.seed}: RMS over '
          f'{config.settle_s:g}-{config.duration_s:g} s, dt {config.dt_s * 1e3:g} ms')
    for key, label, unit in ROWS:
        print(f'  {label:<28} {_get(rms, key):12.6g} {unit}')
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """Run the distributed HIL; print the RMS table read back from the recording."""
    from gear_hil.analysis.signals import rms_table
    from gear_hil.contract.node_params import PlantNodeParams
    from gear_hil.stack.run import run_distributed

    if args.rate is not None:
        if not args.rate > 0:
            raise UsageError(f'--rate: must be > 0, got {args.rate:g}')
        args.dt = 1.0 / args.rate
    if args.domain_id is not None:
        check_domain_id(args.domain_id, '--domain-id')
    config = config_from_args(args, args.mode)
    scenario = None
    if args.scenario is not None:
        from gear_hil.stack.faults import Scenario

        scenario = Scenario.from_yaml(args.scenario)  # a bad file: exit 2, nothing started
        last_s = (config.n_steps - 1) * config.dt_s  # the time of the run's last step
        late = [f for f in scenario.node_faults if f.at_s > last_s + 1e-9]
        if late:  # it would never happen: say so now rather than run without it
            raise UsageError(f'--scenario: {late[0].action} {late[0].node} at {late[0].at_s:g} s '
                             f'is after the run\'s last step ({last_s:g} s)')
    out = _new_output(args.out, 'run')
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
                                  cpu_dma_latency_us=args.cpu_dma_latency_us)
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
                              'config': {**summary_config(config),
                                         'runway_source': source}}, indent=2))
        else:
            print(f'recorded {out}: {sum(outcome.counts.values())} messages '
                  f'(logs: {outcome.log_dir})')
            for key, label, unit in ROWS:
                print(f'  {label:<28} {_get(rms, key):12.6g} {unit}')
    return 0 if outcome.ok else 1


def cmd_demo(args: argparse.Namespace) -> int:
    """Passive and active on the same runways, side by side with the paper."""
    import numpy as np

    from gear_hil.analysis import published as paper
    from gear_hil.analysis.report import reduction_pct

    n = args.seeds
    if n < 1:
        raise UsageError(f'--seeds: must be >= 1, got {n}')
    per_run = {}
    for mode in ('passive', 'active'):
        config = config_from_args(args, mode)
        with progress_bar(f'demo {mode}', args.quiet) as bar:
            res = simulate(config, batch=None if n == 1 else n, progress=bar)
        per_run[mode] = res.rms(reduce=None)
    rp = config.runway
    seeds = f'seed {rp.seed}' if n == 1 else f'seeds {rp.seed}..{rp.seed + n - 1} (mean +/- sd)'
    print(f'grade {rp.grade} at {rp.speed_m_per_s:g} m/s, {seeds}, RMS over '
          f'{config.settle_s:g}-{config.duration_s:g} s (dt {config.dt_s * 1e3:g} ms), '
          'passive and active on the same runway')
    print(f'  {"response":<26} {"passive":>18} {"active":>18} {"reduction %":>14}   '
          f'{"paper: passive":>14} {"active":>7} {"red. %":>7}')
    show_paper = rp.grade == 'D' and rp.speed_m_per_s == 18.0

    def fmt(v, spec):
        v = np.atleast_1d(v)
        sd = f' +/- {v.std(ddof=1):.2g}' if n > 1 else ''
        return format(v.mean(), spec) + sd

    for key, label, unit in ROWS:
        pas, act = _get(per_run['passive'], key), _get(per_run['active'], key)
        red = np.atleast_1d(reduction_pct(pas, act))
        line = f'  {label:<26} {fmt(pas, ".4g"):>18} {fmt(act, ".4g"):>18} {fmt(red, ".1f"):>14}'
        ref = paper.GRADE_D_18.get(key.split('.')[0]) if show_paper else None
        if ref:
            line += f'   {ref[0]:14.4g} {ref[1]:7.4g} {float(reduction_pct(*ref)):7.1f}'
        print(line + f'  [{unit}]')
    print('A negative reduction is an increase. Why our values differ from the paper: '
          'docs/model.md, "Results against the paper".')
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Measure offline plant steps per second."""
    from gear_hil.cli.bench import run_bench, run_dds_bench

    if args.analysis:
        return analyze_cmd.main_bench(args.analysis)
    for flag, value in (('--steps', args.steps), ('--batch', args.batch)):
        if value < 1:
            raise UsageError(f'{flag}: must be >= 1, got {value}')

    for line in run_bench(args.steps, args.batch):
        print(line, flush=True)
    if not args.offline_only:
        for line in run_dds_bench(args.lockstep_seconds, args.realtime_seconds):
            print(line, flush=True)
    return 0


COMMANDS = {'simulate': cmd_simulate, 'run': cmd_run, 'demo': cmd_demo, 'bench': cmd_bench,
            'report': report.run, 'paper': paper_cmd.run, 'tune': tune_cmd.run,
            'analyze': analyze_cmd.run, 'recover': recover_cmd.run,
            'conformance': conformance_cmd.run, 'replay': replay_cmd.run}


def _flag_message(exc: ParameterError) -> str:
    flag = FLAGS.get(exc.field)
    text = str(exc)
    return f'{flag}: {text.split(": ", 1)[-1]}' if flag else text


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``gear-hil``; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except UsageError as exc:
        print(f'gear-hil: error: {exc}', file=sys.stderr)
    except ParameterError as exc:
        print(f'gear-hil: error: {_flag_message(exc)}', file=sys.stderr)
    except (GearHilError, RunwayError) as exc:
        print(f'gear-hil: error: {exc}', file=sys.stderr)
    except KeyboardInterrupt:
        print('gear-hil: interrupted', file=sys.stderr)
        return 130
    return EXIT_BAD_INPUT


if __name__ == '__main__':
    sys.exit(main())
