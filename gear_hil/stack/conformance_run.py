"""``gear-hil conformance --plant "COMMAND"``: the hardware-swap kit's contract test.

COMMAND (split like a shell would, :func:`shlex.split`; not run through a shell) starts
the plant under test: a rig's hardware bridge, or e.g. ``python -m gear_sim.node --ros-args
-p realtime:=true -p dt_s:=0.002 -p duration_s:=60``. It runs on an isolated ROS domain
with localhost discovery (:func:`gear_hil.stack.run.isolated_env`) beside the real controllers
(three pid_node, real time) and runway_node, and the kit's node
(:mod:`gear_hil.nodes.conformance`), which relays the controllers' commands and, for one
gear, overrides and withholds them. At the end every process started is stopped by its
process group (SIGINT, SIGKILL after a grace period) and the record is checked
(:func:`gear_hil.stack.conformance.check`). Exit 0: every check passed; 1: any failed; 2: bad
input. docs/hardware.md describes the contract and the checks.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import os
from pathlib import Path
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

#: Wall seconds for the processes to stop after SIGINT before SIGKILL.
GRACE_S = 5.0
#: Wall seconds the kit waits after the plant process ended (to record its last messages).
AFTER_PLANT_S = 1.0
#: A kit backlog above this is noted in the report.
KIT_BACKLOG_S = 0.1


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``conformance`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser('conformance', help='check a plant or hardware bridge against the '
                       'interface contract, with the real controllers')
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
    p.add_argument('--domain-id', type=int, metavar='N',
                   help='ROS domain of the test (default: a random free-looking one, 1-101)')
    p.add_argument('--json', action='store_true', help='print the report as one JSON object')
    p.add_argument('--out', metavar='REPORT',
                   help='also write the report to this new file (JSON if it ends in .json, '
                   'else the table); never overwritten')
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    return p


@dataclass(frozen=True)
class KitOutcome:
    """What one conformance run produced."""

    report: object  # gear_hil.stack.conformance.Report
    collected: object  # gear_hil.stack.conformance.Collected
    exit_codes: dict
    log_dir: Path


def plant_argv(command: str) -> list[str]:
    """Split COMMAND and check that its program exists; raise UsageError otherwise."""
    from gear_hil.base.errors import CommandLineError as UsageError  # = gear_hil.cli.main.UsageError

    try:
        argv = shlex.split(command)
    except ValueError as exc:
        raise UsageError(f'--plant: cannot split {command!r}: {exc}') from None
    if not argv:
        raise UsageError('--plant: empty command')
    exe = argv[0]
    found = shutil.which(exe) if os.sep not in exe else (
        exe if os.path.isfile(exe) and os.access(exe, os.X_OK) else None)
    if found is None:
        raise UsageError(f'--plant: command not found: {exe}')
    return argv


def plan_of(args: argparse.Namespace):
    """Build the kit's Plan from the options; a bad value names its flag."""
    from gear_hil.base.errors import CommandLineError as UsageError  # = gear_hil.cli.main.UsageError
    from gear_hil.contract.conformance_plan import Plan
    from gear_hil.base.errors import ParameterError
    from gear_hil.base.params import from_mapping

    flags = {'duration_s': '--duration', 'rate_hz': '--rate', 'step_m': '--step',
             'limits.response_time_s': '--response-time',
             'limits.fallback_time_s': '--fallback-time'}
    try:
        return from_mapping(Plan, {
            'duration_s': args.duration, 'rate_hz': args.rate, 'gear': args.gear,
            'step_m': args.step, 'limits': {'response_time_s': args.response_time,
                                            'fallback_time_s': args.fallback_time}})
    except ParameterError as exc:
        raise UsageError(f'{flags.get(exc.field, exc.field)}: '
                         f'{str(exc).split(": ", 1)[-1]}') from None


def _stop(popen: subprocess.Popen, grace_s: float = GRACE_S) -> int:
    """SIGINT the process group (each child leads its own), wait, SIGKILL; return the code."""
    if popen.poll() is None:
        try:
            os.killpg(popen.pid, signal.SIGINT)
            popen.wait(grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(popen.pid, signal.SIGKILL)
            popen.wait()
        except ProcessLookupError:
            popen.wait()
    try:  # whatever the group left behind (a shell wrapper's children)
        os.killpg(popen.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    return popen.returncode


def run_kit(plan, argv: list[str], domain_id: int | None, startup_timeout_s: float,
            progress=None) -> KitOutcome:
    """Start the kit, controllers, runway and the plant; stop them all; check the record."""
    import numpy as np
    import yaml

    from gear_hil.base.errors import CommandLineError as UsageError  # = gear_hil.cli.main.UsageError
    from gear_hil.stack.conformance import (Collected, Collector, check, kit_backlog_s,
                                      kit_valve_topic)
    from gear_hil.contract.node_params import ConformanceNodeParams
    from gear_hil.stack.run import MODULES, restore_handlers, terminate_as_interrupt, isolated_env
    from gear_hil.contract.topics import valve_topic
    from gear_hil.base.gears import GEARS

    log_dir = Path(tempfile.mkdtemp(prefix='gear-hil-conformance-'))
    record = log_dir / 'record.npz'
    params = ConformanceNodeParams(plan=plan, output_path=str(record),
                                   startup_timeout_s=startup_timeout_s)
    params_file = log_dir / 'kit.yaml'
    params_file.write_text(yaml.safe_dump({'conformance': {'ros__parameters':
                                                           params.to_dict()}}))
    env = isolated_env(domain_id)
    started: dict[str, subprocess.Popen] = {}

    def start(name: str, cmd: list[str]) -> subprocess.Popen:
        with open(log_dir / f'{name}.log', 'wb') as fh:
            p = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
        started[name] = p
        return p

    py = [sys.executable, '-m']
    rt = ['-p', 'realtime:=true', '-p', f'dt_s:={plan.dt_s!r}']
    codes: dict[str, int] = {}
    plant_end, timed_out, begin, deadline = None, False, time.monotonic(), 0.0
    previous = terminate_as_interrupt()  # SIGTERM, SIGHUP: stop like Ctrl-C
    try:
        kit = start('conformance', py + ['gear_hil.nodes.conformance', '--ros-args',
                                         '--params-file', str(params_file)])
        for g in GEARS:
            start(f'pid_{g}', py + [MODULES['pid_node'], '--ros-args', '-r',
                                    f'__node:=pid_{g}', '-p', f'gear:={g}', *rt, '-r',
                                    f'{valve_topic(g)}:={kit_valve_topic(g)}'])
        start('runway_node', py + [MODULES['runway_node'], '--ros-args', *rt, '-p',
                                   f'duration_s:={plan.duration_s + 3600.0!r}'])
        try:
            plant = start('plant', argv)
        except OSError as exc:
            raise UsageError(f'--plant: cannot start {argv[0]}: '
                             f'{exc.strerror or exc}') from None
        begin = time.monotonic()
        deadline = begin + startup_timeout_s + 2.0 * plan.duration_s + 30.0
        plant_end = None
        while kit.poll() is None and not timed_out:
            timed_out = time.monotonic() >= deadline
            if plant_end is None and plant.poll() is not None:
                plant_end = time.monotonic()
            if plant_end is not None and time.monotonic() - plant_end > AFTER_PLANT_S:
                break
            if progress is not None:
                progress(int(time.monotonic() - begin), int(plan.duration_s) + 5)
            time.sleep(0.1)
    finally:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            # The plant first, the kit last (it writes the record when it stops).
            for name in ['plant', *[n for n in started if n not in ('plant', 'conformance')],
                         'conformance']:
                if name in started:
                    codes[name] = _stop(started[name])
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
            restore_handlers(previous)
    notes = []
    try:
        with np.load(record) as arrays:
            collected = Collected.from_arrays(dict(arrays))
    except (OSError, ValueError) as exc:
        notes.append(f'the kit left no record ({exc}); see {log_dir}/conformance.log')
        collected = Collector(plan).collected()
    if plant_end is not None:
        notes.append(f'the plant exited by itself, before the kit had finished, with code '
                     f'{codes.get("plant")} (log: {log_dir}/plant.log)')
    elif timed_out:
        notes.append(f'stopped after {deadline - begin:.0f} s of wall time: the kit had not '
                     f'finished (log: {log_dir}/conformance.log)')
    backlog = kit_backlog_s(collected)
    if backlog > KIT_BACKLOG_S:
        notes.append(f'the kit fell up to {1e3 * backlog:.0f} ms behind the plant\'s stamps: '
                     'on a loaded machine the timing checks may blame the plant for the '
                     "kit's own delay (try a lower --rate or a quieter machine)")
    collected = collected.replace(plant_exit=codes.get('plant'),
                                  notes=collected.notes + tuple(notes))
    return KitOutcome(check(collected), collected, codes, log_dir)


def document(outcome: KitOutcome, command: str) -> dict:
    """Return the JSON report of a run."""
    c = outcome.collected
    return {'passed': outcome.report.passed,
            'checks': [k.as_dict() for k in outcome.report.checks],
            'failed': outcome.report.failed(), 'plant': command,
            'plan': c.plan.to_dict(), 'exit_codes': outcome.exit_codes,
            'notes': list(c.notes), 'logs': str(outcome.log_dir)}


def text(outcome: KitOutcome, command: str) -> str:
    """Return the pass/fail table with a header and the notes."""
    c = outcome.collected
    lines = [f'gear-hil conformance: {command}',
             f'  {c.plan.rate_hz:g} Hz, {c.plan.duration_s:g} s of plant time, gear '
             f'{c.plan.gear} stepped by {c.plan.step_m * 1e3:g} mm; logs {outcome.log_dir}',
             '', outcome.report.table()]
    lines += [f'note: {n}' for n in c.notes]
    return '\n'.join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the kit against ``--plant``; print the report; 0 pass, 1 fail."""
    from gear_hil.base.errors import CommandLineError as UsageError  # = gear_hil.cli.main.UsageError
    from gear_hil.base.progress import progress_bar

    argv = plant_argv(args.plant)
    plan = plan_of(args)
    if args.domain_id is not None:
        from gear_hil.base.params import check_domain_id

        check_domain_id(args.domain_id, '--domain-id')  # as gear-hil run
    if not (args.startup_timeout > 0):
        raise UsageError(f'--startup-timeout: must be > 0, got {args.startup_timeout:g}')
    out = Path(args.out) if args.out else None
    if out is not None and (out.exists() or not out.parent.is_dir()):
        raise UsageError(f'--out: {out} ' + ('exists; reports are never overwritten'
                                            if out.exists() else 'is in no existing folder'))
    with progress_bar('conformance', args.quiet) as bar:
        outcome = run_kit(plan, argv, args.domain_id, args.startup_timeout, bar)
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
            raise UsageError(f'--out: {out} exists; reports are never overwritten') from None
    return 0 if outcome.report.passed else 1
