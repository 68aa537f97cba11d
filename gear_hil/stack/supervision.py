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

"""Node faults and supervision of a run: what to kill or restart when, and what happened.

:class:`FaultPlan` holds a scenario's node faults (gear_hil.stack.faults.NodeFault) still
to apply, the :class:`ProcessEvent` of every kill, restart and unplanned end so far, and
the run's recordings (a restarted recorder writes a new file,
:func:`recording_segment_path`). :class:`Supervisor` talks to the supervisor node
(gear_hil.nodes.supervisor) over its pipes: the simulation time in (:class:`SimTime`),
``gear-hil run``'s statuses out, to /diagnostics. docs/faults.md, "Process faults and
recovery", has the rules.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import json
import math
from pathlib import Path
import signal
import threading

from gear_hil.contract.topics import ERROR as ERROR_LEVEL, WARN as WARN_LEVEL
from gear_hil.stack.processes import Child
import yaml


@dataclass(frozen=True)
class ProcessEvent:
    """Something that happened to one process during a run.

    ``kind``: ``killed`` (SIGKILL by the scenario), ``restarted`` (started again by the
    scenario), ``skipped`` (a kill of a process that was not running), ``exited`` (it
    ended by itself with a non-zero code, or was killed from outside: ``code`` < 0 is the
    signal), ``not_recording`` (a restarted recorder that had recorded no /clock yet
    when the run ended) or ``left`` (the plant on the other machine of a run across two
    went away before its last step). ``t_s`` is the simulation time (None before the first
    /clock).
    """

    name: str
    kind: str
    t_s: float | None
    code: int | None = None
    detail: str = ''

    @property
    def expected(self) -> bool:
        """Whether the scenario asked for it."""
        return self.kind in ('killed', 'restarted', 'skipped')

    def text(self) -> str:
        """Return the event as a phrase, e.g. ``killed (SIGKILL) at t = 4.000 s``."""
        at = '' if self.t_s is None else f' at t = {self.t_s:.3f} s'
        if self.kind == 'killed':
            return f'was killed (SIGKILL){at} by the scenario'
        if self.kind == 'restarted':
            return f'restarted{at}'
        if self.kind == 'skipped':
            return f'was not running{at}: nothing to kill'
        if self.kind == 'not_recording':
            return f'was not recording yet{at}, when the run ended'
        if self.kind == 'left':
            return f'on the rig side left the run{at}, before its last step'
        how = (f'was killed by signal {signal.Signals(-self.code).name}' if self.code < 0
               else f'exited with code {self.code}')
        return how + at + (f': {self.detail}' if self.detail else '')


class SimTime:
    """Simulation time as the supervisor knows it.

    The newest /clock, or, while the time master (the plant) is down, the last one plus the
    wall time since it went down.
    """

    def __init__(self):
        self.t_s: float | None = None
        self._lost: tuple[float, float] | None = None  # (t_s, wall) when the plant went down
        self._resume_s: float | None = None  # the restarted plant's first step time

    def on_clock(self, t_s: float) -> None:
        """Take a /clock reading.

        While the plant is down, readings still in flight from it are ignored (they may be
        newer than the last one seen); the first reading of the restarted plant, at or after
        its start time, ends the outage.
        """
        if self._lost is not None:
            if self._resume_s is None or t_s < self._resume_s - 1e-9:
                return
            self._lost = self._resume_s = None
        self.t_s = t_s if self.t_s is None else max(self.t_s, t_s)

    def master_lost(self, wall_s: float) -> None:
        """Note that the plant went down at wall time ``wall_s``."""
        if self._lost is None and self.t_s is not None:
            self._lost = (self.t_s, wall_s)
            self._resume_s = None

    def master_restarted(self, start_s: float) -> None:
        """Note that a plant was started again, its first step at ``start_s``."""
        if self._lost is not None:
            self._resume_s = start_s

    def now(self, wall_s: float) -> float | None:
        """Return the simulation time at wall time ``wall_s``."""
        lost = self._lost  # read once: the supervisor's reader thread may clear it
        if lost is None:
            return self.t_s
        t_s, since = lost
        return t_s + max(0.0, wall_s - since)


def recording_segment_path(out_path: Path, segment: int) -> Path:
    """Return the file of a restarted recorder: ``run.mcap`` -> ``run-2.mcap``, ``run-3``...

    A taken name moves on to the next free one (``run-2-1.mcap``...): nothing is overwritten.
    """
    path = out_path.with_name(f'{out_path.stem}-{segment}{out_path.suffix}')
    n = 1
    while path.exists():
        path = out_path.with_name(f'{out_path.stem}-{segment}-{n}{out_path.suffix}')
        n += 1
    return path


def last_error_line(log_path: Path) -> str:
    """Return the last ERROR line of a node's log (without rclpy's prefix), or ''."""
    try:
        lines = Path(log_path).read_text(errors='replace').splitlines()
    except OSError:
        return ''
    for line in reversed(lines):
        if '[ERROR]' in line:
            return line.split(']: ', 1)[-1].strip()
    return ''


def _log_says(child: Child, text: str) -> bool:
    """Return whether ``child``'s log holds ``text`` (False while there is no log)."""
    try:
        return text in child.log_path.read_text(errors='replace')
    except OSError:
        return False


def recording(recorder: Child) -> bool:
    """Return whether the recorder records: its log says so once it holds a /clock."""
    return _log_says(recorder, 'recording to ')


def _stepping(plant: Child) -> bool:
    """Whether the plant has started stepping (its log says its peers are connected)."""
    return _log_says(plant, 'peers connected')


class FaultPlan:
    """The node faults still to apply, what happened so far, and the run's recordings."""

    def __init__(self, scenario, dt_s: float, out_path: Path):
        self.faults = sorted(scenario.node_faults, key=lambda f: f.at_s) if scenario else []
        self.dt_s = dt_s
        self.out_path = out_path
        self.events: list[ProcessEvent] = []
        self.recordings: list[Path] = [out_path]
        self.accounted: set[int] = set()  # pids whose end is an event already

    @property
    def pending(self) -> bool:
        """Whether node faults are still to come."""
        return bool(self.faults)

    def due(self, t_s: float | None) -> list:
        """Pop and return the faults whose time has come (none before the first /clock)."""
        out = []
        while self.faults and t_s is not None and t_s >= self.faults[0].at_s:
            out.append(self.faults.pop(0))
        return out

    def will_restart(self, node: str) -> bool:
        """Whether a restart of ``node`` is still to come."""
        return any(f.node == node and f.action == 'restart' for f in self.faults)

    def record(self, event: ProcessEvent, supervisor,
               when: Callable[[], bool] | None = None) -> None:
        """Keep ``event`` and report it on /diagnostics (WARN if planned, else ERROR).

        ``when``: the report waits until it returns True (a restarted recorder's own
        restart is sent once it records, so that it is in its file).
        """
        self.events.append(event)
        if supervisor is not None:
            values = {'node': event.name, 'event': event.kind,
                      't_s': '' if event.t_s is None else f'{event.t_s:.6f}'}
            if event.code is not None:
                values['exit_code'] = event.code
            supervisor.report(WARN_LEVEL if event.expected else ERROR_LEVEL,
                              f'{event.name} {event.text()}', values, when=when)

    def plant_start_s(self, t_s: float) -> float:
        """Return the first step time of a plant restarted at ``t_s``: the next whole step."""
        return math.ceil(t_s / self.dt_s - 1e-9) * self.dt_s

    def recorder_restart_params(self, params: dict, log_dir: Path, t_s: float) -> Path:
        """Write the params file of a restarted recorder: a new file, the story so far."""
        segment = len(self.recordings) + 1
        path = recording_segment_path(self.out_path, segment)
        self.recordings.append(path)
        own = dict(params['recorder_node']['ros__parameters'])
        config = json.loads(own['run_config_json'])
        config['recording'] = {
            'segment': segment, 'restarted_at_s': t_s,
            'previous': [str(p) for p in self.recordings[:-1]],
            'events': [{'node': e.name, 'event': e.kind, 't_s': e.t_s, 'code': e.code}
                       for e in self.events]}
        own.update(output_path=str(path), expected_steps=0, run_config_json=json.dumps(config))
        file = log_dir / f'params-recorder-{segment}.yaml'
        file.write_text(yaml.safe_dump({**params, 'recorder_node': {'ros__parameters': own}},
                                       sort_keys=False))
        return file

    def check_deaths(self, current: dict[str, Child], t_s: float | None, supervisor,
                     realtime: bool) -> bool:
        """Record processes other than the plant that ended; return whether the run is over.

        Real time goes on without them once the plant steps (the others report the loss);
        in lockstep, or before the first step, an unplanned end is the end of the run.
        """
        over = False
        for name, child in current.items():
            code = child.popen.poll()
            if name == 'plant_node' or code is None or child.popen.pid in self.accounted:
                continue
            self.accounted.add(child.popen.pid)
            if code == 0:
                continue  # a clean end by itself (the lockstep recorder holds every step)
            self.record(ProcessEvent(name, 'exited', t_s, code,
                                     last_error_line(child.log_path)), supervisor)
            over = over or not realtime or not _stepping(current['plant_node'])
        return over


class Supervisor:
    """The supervisor node's pipes: simulation time in, /diagnostics statuses out."""

    def __init__(self, child: Child):
        self.child = child
        self.time = SimTime()
        self.matched = 0
        self._queue: list[tuple[Callable[[], bool] | None, str]] = []  # (when, JSON line)
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)  # a match, or the pipe closed
        self._closed = False
        threading.Thread(target=self._read, name='supervisor-stdout', daemon=True).start()

    def _read(self) -> None:
        try:
            for line in self.child.popen.stdout:
                word, _, value = line.strip().partition(' ')
                with self._lock:
                    if word == 'clock' and int(value) >= 0:
                        self.time.on_clock(int(value) / 1e9)
                    elif word == 'matched':
                        self.matched = int(value)
                        self._changed.notify_all()
        finally:
            with self._lock:
                self._closed = True  # the node ended: nothing will match any more
                self._changed.notify_all()

    def wait_matched(self, timeout_s: float) -> bool:
        """Wait until a /diagnostics reader (the recorder) is matched, up to ``timeout_s``.

        Woken by the node's ``matched`` line, or by its end.
        """
        with self._changed:
            self._changed.wait_for(lambda: self.matched >= 1 or self._closed, timeout_s)
            return self.matched >= 1

    def report(self, level: int, message: str, values: dict | None = None,
               when: Callable[[], bool] | None = None) -> None:
        """Queue one ``gear-hil run`` status for /diagnostics, sent once ``when()`` holds."""
        line = json.dumps({'level': level, 'message': message, 'values': values or {}})
        self._queue.append((when, line))
        self.flush()

    def flush(self) -> None:
        """Send the statuses that are due (``when`` is None or returns True)."""
        due, held = [], []
        for q in self._queue:
            (due if q[0] is None or q[0]() else held).append(q)
        self._queue = held
        for _, line in due:
            try:
                self.child.popen.stdin.write(line + '\n')
                self.child.popen.stdin.flush()
            except (OSError, ValueError):
                return  # the supervisor is gone; the run's summary still says it all
