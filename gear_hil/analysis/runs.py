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

"""The two runs a report compares: read, simulated or analysed (pure: no rclpy).

A run comes from an MCAP recording (:func:`read_recording`: each file decoded once, by
:func:`gear_hil.analysis.signals.load`) or from an offline simulation without a file
(:func:`simulated_run`, used by ``gear-hil paper``); :func:`analysed` adds its statistics
after settling (:func:`gear_hil.analysis.signals.analyze`: the RMS table and PSDs
``gear-hil analyze`` gives), as a :class:`Recording`, which the figures
(gear_hil.analysis.figures) and the report (gear_hil.analysis.report) take.
:func:`comparability` says why two runs are not a like-for-like pair. Also here: what every
report is computed and drawn with (:class:`ReportOptions`) and its error (:class:`ReportError`).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, TYPE_CHECKING

from gear_hil.base.errors import GearHilError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import param, Params
from gear_hil.contract import topics as names
import numpy as np

if TYPE_CHECKING:
    from gear_hil.analysis.signals import Analysis, Run, Signal
    from gear_hil.sim.simulate import SimConfig, SimResult

#: Topics a report needs, all with one message per step.
TOPICS = (names.AIRFRAME_ACCEL, names.AIRFRAME_STATE, names.RUNWAY,
          *(names.strut_topic(g) for g in GEARS))

#: The signals a report uses (names of :data:`gear_hil.analysis.signals.SIGNALS`), and the
#: gear_sim output each is in an offline simulation (what gear_hil.nodes.export records).
SIGNAL_OUTPUTS = {
    'bounce_accel': 'bounce_accel_m_per_s2', 'pitch_accel': 'pitch_accel_rad_per_s2',
    'roll_accel': 'roll_accel_rad_per_s2', 'bounce_disp': 'bounce_m',
    'pitch_disp': 'pitch_rad', 'roll_disp': 'roll_rad',
    **{f'strut_travel.{g}': f'{g}_strut_m' for g in GEARS},
    **{f'runway.{g}': f'{g}_elevation_m' for g in GEARS},
}


class ReportError(GearHilError, ValueError):
    """A recording cannot be reported on, or the report cannot be written (one line)."""


@dataclass(frozen=True)
class ReportOptions(Params):
    """How a report is computed and drawn (the PSD settings are gear_hil.analysis.signals's)."""

    settle_s: float = param(5.0, 'initial sim time left out of the table and the PSDs',
                            unit='s', min=0.0)
    window_s: float = param(10.0, 'length of the plotted time histories, from settle_s '
                            '(the paper plots 10 s)', unit='s', min=0.0, min_exclusive=True)
    dpi: int = param(100, 'PNG resolution', unit='1/inch', min=30, max=300)


def n_samples(run: Run) -> int:
    """Return the number of fuselage acceleration samples of a run (one per step)."""
    return len(run.signals['bounce_accel'])


def step_s(run: Run) -> float:
    """Step, from the stamps (median spacing); 0 for a single sample."""
    t = run.signals['bounce_accel'].time_s
    return float(np.median(np.diff(t))) if len(t) > 1 else 0.0


def duration_s(run: Run) -> float:
    """Return the simulated time covered: last stamp plus one step."""
    return float(run.signals['bounce_accel'].time_s[-1]) + step_s(run)


def describe(run: Run) -> str:
    """One phrase naming the scenario (grade, speed, seed), from the run configuration."""
    cfg = run.config
    if not cfg:
        return Path(run.path).name
    rw = cfg.get('runway') or {}
    parts = [f'grade {rw["grade"]}' if 'grade' in rw else '',
             f'{rw["speed_m_per_s"]:g} m/s' if 'speed_m_per_s' in rw else '',
             f'seed {rw["seed"]}' if 'seed' in rw else '']
    return ', '.join(p for p in parts if p) or Path(run.path).name


@dataclass(frozen=True, eq=False)
class Recording:
    """One run as a report draws it: its signals and their statistics after settling.

    ``run`` is :func:`read_recording` of a file or :func:`simulated_run` of an offline
    simulation; ``stats`` is :func:`gear_hil.analysis.signals.analyze` of it (RMS table, PSDs).
    Build it with :func:`analysed`.
    """

    run: Run
    stats: Analysis

    def __getitem__(self, name: str) -> Signal:
        """Return one named signal."""
        return self.run.signals[name]

    @property
    def config(self) -> Mapping | None:
        """The run configuration (recording metadata ``gear_hil`` / ``config``), or None."""
        return self.run.config

    @property
    def n_samples(self) -> int:
        """Number of fuselage acceleration samples (one per step)."""
        return n_samples(self.run)

    @property
    def dt_s(self) -> float:
        """Step, from the stamps (median spacing)."""
        return step_s(self.run)

    @property
    def duration_s(self) -> float:
        """Return the simulated time covered: last stamp plus one step."""
        return duration_s(self.run)

    def describe(self) -> str:
        """One phrase naming the scenario (grade, speed, seed)."""
        return describe(self.run)


def read_recording(path: str | Path) -> Run:
    """Load the signals a report needs from a recording (file or bag folder), decoding it once.

    Raises
    ------
    ReportError
        The file is missing or unreadable, or lacks a contract topic or signal.
    RecordingFormatError
        Not MCAP, or corrupt.

    """
    from gear_hil.analysis.signals import load, SIGNALS

    path = Path(path)
    if not path.exists():  # a file, or a rosbag2 bag folder (load reads both)
        raise ReportError(f'{path}: no such file or directory')
    try:
        run = load(path, signals=SIGNAL_OUTPUTS, controller_state=True)
    except OSError as exc:
        raise ReportError(f'{path}: cannot read: {exc.strerror or exc}') from None
    missing = [t for t in TOPICS if t not in run.topics or len(run.topics[t].stamp_ns) == 0]
    if missing:
        raise ReportError(f'{path}: no messages on {", ".join(missing)}; '
                          'not a gear_hil recording?')
    for name in SIGNAL_OUTPUTS:
        if name not in run.signals:
            topic, field, column, _ = SIGNALS[name]
            raise ReportError(f'{path}: {topic} has no {field}[{column}]; '
                              'not a gear_hil recording?')
    return run


def simulated_run(config: SimConfig, result: SimResult) -> Run:
    """Return the report's signals of a kept single offline run, without writing a file.

    The same stamps (round(k dt) ns) and values a recording of it by
    ``gear_hil.nodes.export.write_offline_mcap`` holds after :func:`read_recording`; ``config``
    is ``config.to_dict()``, the configuration that recording stores.

    Raises
    ------
    ValueError
        ``result`` is a batch, or was not simulated with ``keep=True``.

    """
    from gear_hil.analysis.signals import Run, Signal, SIGNALS

    if result.rows is None or result.batch is not None:
        raise ValueError('simulated_run needs a single run simulated with keep=True')
    n = config.n_steps
    stamp = np.rint(np.arange(n) * config.dt_s * 1e9).astype(np.int64)
    values = result.signals
    if values.values.shape[0] < n:
        raise ValueError(f'the run holds {values.values.shape[0]} steps, its config {n}')
    signals = {name: Signal(name, SIGNALS[name][3], stamp, np.array(values[output][:n]))
               for name, output in SIGNAL_OUTPUTS.items()}
    return Run(path=Path(f'simulated {config.mode} run'), signals=MappingProxyType(signals),
               topics=MappingProxyType({}), metadata=MappingProxyType({}),
               config=MappingProxyType(config.to_dict()), finished=True,
               decoders=MappingProxyType({}))


def analysed(run: Run, settle_s: float) -> Recording:
    """``run`` with its statistics after ``settle_s`` (:func:`gear_hil.analysis.signals.analyze`).

    Raises
    ------
    ReportError
        ``settle_s`` leaves fewer than two samples.

    """
    from gear_hil.analysis.signals import analyze

    n, dt, total = n_samples(run), step_s(run), duration_s(run)
    if n < 2 or not settle_s < total - dt:
        raise ReportError(f'settle {settle_s:g} s leaves fewer than two samples of '
                          f'{run.path} ({total:g} s recorded)')
    try:
        return Recording(run, analyze(run, settle_s))
    except ValueError as exc:
        raise ReportError(f'{run.path}: {exc}') from None


def comparability(passive: Run, active: Run) -> tuple[str, ...]:
    """Why two runs are not a like-for-like pair (empty when they are).

    Checks the step and length from the stamps, and the runway (seed, grade, speed and
    the rest of the runway section) and each run's mode from the metadata.
    """
    problems = []
    dt_p, dt_a = step_s(passive), step_s(active)
    if not math.isclose(dt_p, dt_a, rel_tol=1e-9, abs_tol=1e-12):
        problems.append(f'dt {dt_p * 1e3:g} ms vs {dt_a * 1e3:g} ms')
    if n_samples(passive) != n_samples(active) or not math.isclose(
            duration_s(passive), duration_s(active), rel_tol=1e-9, abs_tol=1e-9):
        problems.append(f'duration {duration_s(passive):g} s ({n_samples(passive)} steps) vs '
                        f'{duration_s(active):g} s ({n_samples(active)} steps)')
    for run, mode in ((passive, 'passive'), (active, 'active')):
        if run.config is None:
            problems.append(f'{Path(run.path).name} holds no gear_hil run configuration '
                            '(runway seed, grade and speed not checked)')
        elif run.config.get('mode', mode) != mode:
            problems.append(f'the --{mode} recording is a {run.config.get("mode")} run')
    if passive.config is not None and active.config is not None:
        rp, ra = passive.config.get('runway') or {}, active.config.get('runway') or {}
        for key in sorted(set(rp) | set(ra)):
            if rp.get(key) != ra.get(key):
                problems.append(f'runway {key} {rp.get(key)} vs {ra.get(key)}')
    return tuple(problems)
