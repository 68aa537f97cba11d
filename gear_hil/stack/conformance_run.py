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

"""``gear-hil conformance --plant "COMMAND"``: the hardware-swap kit's contract test.

COMMAND (split like a shell would, :func:`shlex.split`; not run through a shell) starts
the plant under test: a rig's hardware bridge, or e.g. ``python -m gear_sim.node --ros-args
-p realtime:=true -p dt_s:=0.002 -p duration_s:=60``. It runs on an isolated ROS domain
with localhost discovery (:func:`gear_hil.stack.fastdds.isolated_env`) beside the real
controllers (three pid_node, real time) and runway_node, and the kit's node
(:mod:`gear_hil.nodes.conformance`), which relays the controllers' commands and, for one
gear, overrides and withholds them. At the end every process started is stopped by its
process group (SIGINT, SIGKILL after a grace period; :mod:`gear_hil.stack.processes`) and
the record is checked
(:func:`gear_hil.stack.conformance.check`). Exit 0: every check passed; 1: any failed; 2: bad
input. docs/hardware.md describes the contract and the checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import signal
import sys
import tempfile
import time

#: Wall seconds for the processes to stop after SIGINT before SIGKILL.
GRACE_S = 5.0
#: Wall seconds the kit waits after the plant process ended (to record its last messages).
AFTER_PLANT_S = 1.0
#: A kit backlog above this, while the plant kept time, is noted in the report.
KIT_BACKLOG_S = 0.1
#: The note that the kit ran late begins with this.
KIT_LATE_NOTE = 'the loop ran up to'


@dataclass(frozen=True)
class KitOutcome:
    """What one conformance run produced."""

    report: object  # gear_hil.stack.conformance.Report
    collected: object  # gear_hil.stack.conformance.Collected
    exit_codes: dict
    log_dir: Path
    #: Controllers that exited by themselves while the kit ran (a law that refused to run).
    gone: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """Every check passed and every controller ran to the end."""
        return bool(self.report.passed) and not self.gone


def run_kit(plan, argv: list[str], domain_id: int | None, startup_timeout_s: float,
            progress=None, controllers: dict | None = None,
            lifecycle_node: str = '') -> KitOutcome:
    """Start the kit, controllers, runway and the plant; stop them all; check the record.

    ``controllers``: the ROS parameters of ``pid_<gear>`` (its law), as ``gear-hil run``
    writes them; None: the PID's defaults. ``lifecycle_node``: a managed plant's node,
    which the kit's node configures and activates (empty: the plant starts by itself).
    """
    from gear_hil.base.errors import CommandLineError
    from gear_hil.base.gears import GEARS
    from gear_hil.contract.node_params import ConformanceNodeParams
    from gear_hil.contract.topics import valve_topic
    from gear_hil.stack import processes
    from gear_hil.stack.conformance import check, Collected, Collector, kit_valve_topic
    from gear_hil.stack.fastdds import isolated_env
    from gear_hil.stack.processes import (Child, restore_handlers, signals_blocked,
                                          terminate_as_interrupt)
    from gear_hil.stack.run import MODULES
    import numpy as np
    import yaml

    log_dir = Path(tempfile.mkdtemp(prefix='gear-hil-conformance-'))
    record = log_dir / 'record.npz'
    params = ConformanceNodeParams(plan=plan, output_path=str(record),
                                   startup_timeout_s=startup_timeout_s,
                                   lifecycle_node=lifecycle_node)
    params_file = log_dir / 'kit.yaml'
    params_file.write_text(yaml.safe_dump({'conformance': {'ros__parameters':
                                                           params.to_dict()}}))
    laws: list[str] = []
    if controllers:
        laws_file = log_dir / 'controllers.yaml'
        laws_file.write_text(yaml.safe_dump(controllers, sort_keys=False))
        laws = ['--params-file', str(laws_file)]
    env = isolated_env(domain_id)
    started: dict[str, Child] = {}

    def start(name: str, cmd: list[str]) -> Child:
        # Each leads a process group of its own: stopped with whatever it started.
        started[name] = processes.start(name, cmd, log_dir / f'{name}.log', env, group=True)
        return started[name]

    py = [sys.executable, '-m']
    rt = ['-p', 'realtime:=true', '-p', f'dt_s:={plan.dt_s!r}']
    codes: dict[str, int] = {}
    gone: list[str] = []  # controllers that exited by themselves while the kit ran
    laws_run: list[str] = []
    plant_end, timed_out, begin, deadline = None, False, time.monotonic(), 0.0
    previous = terminate_as_interrupt()  # SIGTERM, SIGHUP: stop like Ctrl-C
    try:
        kit = start('conformance', py + ['gear_hil.nodes.conformance', '--ros-args',
                                         '--params-file', str(params_file)])
        central = bool(controllers) and 'central_controller' in controllers
        if central:  # one law for the three gears
            start('central_controller', py + [
                MODULES['central_controller'], '--ros-args', '-r', '__node:=central_controller',
                *laws, *rt, *[arg for g in GEARS
                              for arg in ('-r', f'{valve_topic(g)}:={kit_valve_topic(g)}')]])
        for g in GEARS if not central else ():
            start(f'pid_{g}', py + [MODULES['pid_node'], '--ros-args', '-r',
                                    f'__node:=pid_{g}', *laws,
                                    '-p', f'gear:={g}', *rt, '-r',
                                    f'{valve_topic(g)}:={kit_valve_topic(g)}'])
        start('runway_node', py + [MODULES['runway_node'], '--ros-args', *rt, '-p',
                                   f'duration_s:={plan.duration_s + 3600.0!r}'])
        try:
            plant = start('plant', argv)
        except OSError as exc:
            raise CommandLineError(f'--plant: cannot start {argv[0]}: '
                                   f'{exc.strerror or exc}') from None
        begin = time.monotonic()
        deadline = begin + startup_timeout_s + 2.0 * plan.duration_s + 30.0
        plant_end = None
        laws_run = [n for n in started if n == 'central_controller' or n.startswith('pid_')]
        while kit.poll() is None and not timed_out:
            timed_out = time.monotonic() >= deadline
            gone += [n for n in laws_run if n not in gone and started[n].poll() is not None]
            if laws_run and len(gone) == len(laws_run):
                break  # no controller left (e.g. a law that refused to run): nothing to test
            if plant_end is None and plant.poll() is not None:
                plant_end = time.monotonic()
            if plant_end is not None and time.monotonic() - plant_end > AFTER_PLANT_S:
                break
            if progress is not None:
                progress(int(time.monotonic() - begin), int(plan.duration_s) + 5)
            time.sleep(0.1)
    finally:
        try:
            with signals_blocked({signal.SIGINT, signal.SIGTERM}):
                # The plant first, the kit last (it writes the record when it stops).
                for name in ['plant', *[n for n in started
                                        if n not in ('plant', 'conformance')],
                             'conformance']:
                    if name in started:
                        codes[name] = started[name].stop(GRACE_S)
        finally:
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
    if laws_run and len(gone) == len(laws_run):
        notes.append('the kit stopped early: every controller had exited by itself')
    for name in gone:  # e.g. a law that needs the IMU, on a bridge without one
        notes.append(f'{name} exited by itself with code {codes.get(name)}'
                     f'{_refusal(log_dir / f"{name}.log")} (log: {log_dir}/{name}.log)')
    late = kit_late_note(collected)
    notes += [late] if late else []
    collected = collected.replace(plant_exit=codes.get('plant'),
                                  notes=collected.notes + tuple(notes))
    return KitOutcome(check(collected), collected, codes, log_dir, tuple(gone))


def kit_late_note(collected) -> str | None:
    """Return the note that the kit itself ran behind the plant, or None.

    Only when both hold: the kit's backlog (:func:`~gear_hil.stack.conformance.kit_backlog_s`,
    p99 - p1 of receive time minus stamp) is above :data:`KIT_BACKLOG_S`, and the plant
    kept time: the drift of receive time minus stamp (1 s minima,
    :func:`~gear_hil.stack.conformance.lag_drift_s`, the measure of the check "stamps track
    the wall clock") is within the plan's ``wall_spread_s``. A plant whose stamps drift
    away from the wall clock gets no note: its own lateness is not the kit's.
    """
    from gear_hil.contract.topics import strut_topic
    from gear_hil.stack.conformance import kit_backlog_s, lag_drift_s

    backlog = kit_backlog_s(collected)
    s = collected.series.get(strut_topic(collected.plan.gear))
    if backlog <= KIT_BACKLOG_S or s is None or len(s) < 3:
        return None
    drift = lag_drift_s(s.stamp_ns, s.wall_ns)
    if not drift <= collected.plan.limits.wall_spread_s:
        return None
    return (f"{KIT_LATE_NOTE} {1e3 * backlog:.0f} ms behind the plant's stamps while the "
            f'plant kept time (drift {1e3 * drift:.0f} ms): the step responses leave out the '
            'samples it commanded late, and the rate and response checks may blame the plant '
            "for the kit's own delay (try a lower --rate or a quieter machine)")


def _refusal(log: Path) -> str:
    """Return ``: <why>`` from a controller's ``cannot run:`` log line, or ''."""
    try:
        lines = log.read_text(errors='replace').splitlines()
    except OSError:
        return ''
    why = [ln.split('cannot run: ', 1)[1] for ln in lines if 'cannot run: ' in ln]
    return f': {why[-1]}' if why else ''


def document(outcome: KitOutcome, command: str) -> dict:
    """Return the JSON report of a run."""
    c = outcome.collected
    return {'passed': outcome.passed,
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
    if outcome.gone:
        lines.append(f'FAIL: {", ".join(outcome.gone)} exited by itself while the kit ran '
                     '(see the notes)')
    lines += [f'note: {n}' for n in c.notes]
    return '\n'.join(lines)
