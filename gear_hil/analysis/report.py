"""``gear-hil report``: passive against active from two recordings (pure: no rclpy).

Reads two MCAP recordings (``gear-hil simulate --out`` or ``gear-hil run``) and writes,
into a new folder, a table in the style of the paper's Table 3 (passive RMS, active RMS,
reduction), PNG figures in the style of the paper's Figures 3-13 (runway profile, fuselage
accelerations and displacements, strut travel, passive and active overlaid) plus Welch
PSDs of the accelerations, and ``report.md`` embedding both.

Each file is decoded once, by :func:`gear_hil.analysis.signals.load`; its signals, its RMS table
and its PSDs are those of :func:`gear_hil.analysis.signals.analyze`, so the table and the PSDs
equal what ``gear-hil analyze`` gives for the same recording and settling time. The
figures take :class:`Recording` objects (an analysed :class:`gear_hil.analysis.signals.Run`), so
they can be drawn from an offline simulation without a file (:func:`simulated_run`, used
by ``gear-hil paper``). Figures use matplotlib's object API
(``matplotlib.figure.Figure``, rendered by Agg): no pyplot, no global backend state.
Nothing is ever overwritten: the output folder must be new or empty, and every file is
opened in exclusive-creation mode.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Callable, Mapping, Sequence

import numpy as np

from gear_hil.contract import topics as names
from gear_hil.base.errors import GearHilError
from gear_hil.base.params import Params, param
from gear_hil.analysis.rows import ROWS, get

if TYPE_CHECKING:
    from gear_hil.analysis.signals import Analysis, Run, Signal
    from gear_hil.sim.simulate import SimConfig, SimResult

GEARS = names.GEARS
MARKDOWN_NAME = 'report.md'
PASSIVE_LABEL = 'passive landing gear'
ACTIVE_LABEL = 'active landing gear'
GEAR_LABELS = {'nose': 'nose', 'left_main': 'left main', 'right_main': 'right main'}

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

#: The time-history figures of one run pair, after the paper's Figures 4-10:
#: (file stem, paper figure number, title, [(signal, y label, panel title)]).
TIME_FIGURES = (
    ('fig04_bounce_accel', 4, 'Fuselage bounce acceleration',
     [('bounce_accel', 'bounce acceleration (m/s²)', None)]),
    ('fig05_pitch_accel', 5, 'Fuselage pitch acceleration',
     [('pitch_accel', 'pitch acceleration (rad/s²)', None)]),
    ('fig06_roll_accel', 6, 'Fuselage roll acceleration',
     [('roll_accel', 'roll acceleration (rad/s²)', None)]),
    ('fig07_bounce_disp', 7, 'Fuselage bounce displacement',
     [('bounce_disp', 'bounce displacement (m)', None)]),
    ('fig08_pitch_disp', 8, 'Fuselage pitch displacement',
     [('pitch_disp', 'pitch displacement (rad)', None)]),
    ('fig09_roll_disp', 9, 'Fuselage roll displacement',
     [('roll_disp', 'roll displacement (rad)', None)]),
    ('fig10_strut_travel', 10, 'Shock-strut travel',
     [(f'strut_travel.{g}', 'strut travel (m)', f'{GEAR_LABELS[g]} gear') for g in GEARS]),
)

#: The accelerations whose PSDs are plotted: (response key of the analysis, label, unit).
PSD_SIGNALS = (('bounce_accel', 'bounce acceleration', '(m/s²)²/Hz'),
               ('pitch_accel', 'pitch acceleration', '(rad/s²)²/Hz'),
               ('roll_accel', 'roll acceleration', '(rad/s²)²/Hz'))

#: Figures 11-13 of the paper: one panel per scenario (file stem, number, title, signal,
#: y label). The paper shows one strut; we show the left main gear's.
GRADE_FIGURES = (
    ('fig11_accel_by_grade', 11, 'Fuselage bounce acceleration by runway grade',
     'bounce_accel', 'bounce acceleration (m/s²)'),
    ('fig12_disp_by_grade', 12, 'Fuselage bounce displacement by runway grade',
     'bounce_disp', 'bounce displacement (m)'),
    ('fig13_strut_by_grade', 13, 'Left-main shock-strut travel by runway grade',
     'strut_travel.left_main', 'strut travel (m)'),
)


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


@dataclass(frozen=True)
class TableRow:
    """One line of the comparison table: RMS of a response, passive and active."""

    key: str
    label: str
    unit: str
    passive: float
    active: float

    @property
    def reduction_pct(self) -> float:
        """100 (1 - active / passive); negative when the active gear raises the response."""
        return float(reduction_pct(self.passive, self.active))


@dataclass(frozen=True)
class FigureFile:
    """A written figure: its path, the paper figure it mirrors (or None), a caption."""

    path: Path
    number: int | None
    caption: str
    title: str = ''

    @property
    def label(self) -> str:
        """``Figure 4`` after the paper's numbering, else the title."""
        if self.number is not None:
            return f'Figure {self.number}'
        return self.title or self.path.stem


@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote."""

    out_dir: Path
    markdown: Path
    table: tuple[TableRow, ...]
    figures: tuple[FigureFile, ...]
    problems: tuple[str, ...]


def reduction_pct(passive, active):
    """Reduction of an RMS value in percent, 100 (1 - active / passive).

    Works element-wise on arrays (per seed); a zero passive value gives NaN. A negative
    value means the active gear raised the response.
    """
    passive = np.asarray(passive, float)
    active = np.asarray(active, float)
    with np.errstate(divide='ignore', invalid='ignore'):
        out = 100.0 * (1.0 - active / passive)
    return np.where(passive == 0.0, np.nan, out)


def psd_settings(segment_s: float) -> str:
    """Return the PSD settings in words (those of gear_hil.analysis.signals.statistics)."""
    return (f'scipy.signal.welch, one-sided density, Hann window, {segment_s:g} s segments, '
            '50 % overlap, mean of the analysed window removed')


def read_recording(path: str | Path) -> Run:
    """Load the signals a report needs from a recording, decoding the file once.

    Raises
    ------
    ReportError
        The file is missing or unreadable, or lacks a contract topic or signal.
    RecordingFormatError
        Not MCAP, or corrupt.

    """
    from gear_hil.analysis.signals import SIGNALS, load

    path = Path(path)
    if not path.is_file():
        raise ReportError(f'{path}: {"not a file" if path.exists() else "no such file"}')
    try:
        run = load(path, signals=SIGNAL_OUTPUTS)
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
    from gear_hil.analysis.signals import SIGNALS, Run, Signal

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


def comparison_table(passive_rms: Mapping, active_rms: Mapping) -> tuple[TableRow, ...]:
    """Return the Table 3 style rows from two nested RMS tables (``Analysis.nested('rms')``)."""
    return tuple(TableRow(key, label, unit, float(get(passive_rms, key)),
                          float(get(active_rms, key))) for key, label, unit in ROWS)


def recording_table(passive: Recording, active: Recording) -> tuple[TableRow, ...]:
    """Return the comparison table of two analysed runs: the analysis's RMS of each."""
    return comparison_table(passive.stats.nested('rms'), active.stats.nested('rms'))


def _new_figure(n_panels: int, options: ReportOptions, width_in: float = 8.0):
    """Return a figure of ``n_panels`` stacked axes with fixed margins (in inches).

    Fixed margins instead of a layout engine: constrained layout costs seconds per
    figure on log axes and the labels here have known sizes.
    """
    from matplotlib.figure import Figure

    panel, top, bottom, gap = 2.2, 0.65, 0.6, 0.55
    height = top + bottom + n_panels * panel + (n_panels - 1) * gap
    fig = Figure(figsize=(width_in, height), dpi=options.dpi)
    axes = fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]
    fig.subplots_adjust(left=1.0 / width_in, right=1.0 - 0.25 / width_in,
                        bottom=bottom / height, top=1.0 - top / height, hspace=gap / panel)
    return fig, axes


def _save(fig, path: Path, dpi: int) -> None:
    try:
        with open(path, 'xb') as f:
            fig.savefig(f, format='png', dpi=dpi)
    except FileExistsError:
        raise ReportError(f'{path}: exists; reports never overwrite files') from None
    except OSError as exc:
        raise ReportError(f'{path}: cannot write: {exc.strerror or exc}') from None


def _span(rec: Recording, options: ReportOptions) -> tuple[float, float]:
    t0 = options.settle_s
    return t0, min(t0 + options.window_s, rec.duration_s)


def _window(sig: Signal, t0_s: float, t1_s: float) -> Signal:
    """Return the part of ``sig`` with t0_s <= t <= t1_s (compared in whole ns)."""
    from gear_hil.analysis.signals import Signal

    stamp = sig.stamp_ns
    keep = (stamp >= round(t0_s * 1e9)) & (stamp <= round(t1_s * 1e9))
    return Signal(sig.name, sig.unit, stamp[keep], sig.values[keep])


def _overlay(ax, passive: Signal, active: Signal, ylabel: str) -> None:
    ax.plot(passive.time_s, passive.values, lw=0.8, color='C0', label=PASSIVE_LABEL)
    ax.plot(active.time_s, active.values, lw=0.8, color='C3', alpha=0.85, label=ACTIVE_LABEL)
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3)
    ax.legend(loc='upper right', fontsize='small')


def write_runway_figure(passive: Recording, active: Recording, out_dir: Path,
                        options: ReportOptions, stem: str = 'fig03_runway_profile'
                        ) -> FigureFile:
    """Figure 3: the runway elevation under each gear over the plotted window."""
    t0, t1 = _span(passive, options)
    same = all(np.array_equal(passive[f'runway.{g}'].values, active[f'runway.{g}'].values)
               for g in GEARS)
    fig, (ax,) = _new_figure(1, options)
    for i, g in enumerate(GEARS):
        s = _window(passive[f'runway.{g}'], t0, t1)
        ax.plot(s.time_s, s.values, lw=0.8, color=f'C{i}', label=f'{GEAR_LABELS[g]} track')
    ax.set_ylabel('runway elevation (m)')
    ax.set_xlabel('time (s)')
    ax.grid(True, lw=0.3)
    ax.legend(loc='upper right', fontsize='small')
    fig.suptitle(f'Figure 3 - Runway profile ({passive.describe()})')
    path = out_dir / f'{stem}.png'
    _save(fig, path, options.dpi)
    note = ('the same in both runs' if same else
            'of the passive run; the active run had a different runway')
    return FigureFile(path, 3, f'Runway elevation under the three gears, {t0:g}-{t1:g} s '
                      f'({note}).')


def write_time_figures(passive: Recording, active: Recording, out_dir: Path,
                       options: ReportOptions) -> tuple[FigureFile, ...]:
    """Figures 4-10: responses over the plotted window, passive and active overlaid."""
    t0, t1 = _span(passive, options)
    out = []
    for stem, number, title, panels in TIME_FIGURES:
        fig, axes = _new_figure(len(panels), options)
        for ax, (signal, ylabel, panel_title) in zip(axes, panels):
            _overlay(ax, _window(passive[signal], t0, t1), _window(active[signal], t0, t1),
                     ylabel)
            if panel_title:
                ax.set_title(panel_title, fontsize='medium')
        axes[-1].set_xlabel('time (s)')
        fig.suptitle(f'Figure {number} - {title} ({passive.describe()})')
        path = out_dir / f'{stem}.png'
        _save(fig, path, options.dpi)
        out.append(FigureFile(path, number, f'{title}, passive and active, {t0:g}-{t1:g} s.'))
    return tuple(out)


def has_psd(rec: Recording) -> bool:
    """Whether the analysis gave PSDs of the accelerations (it needs uniform samples)."""
    return all(key in rec.stats.stats and len(rec.stats.stats[key].psd) > 1
               for key, _, _ in PSD_SIGNALS)


def write_psd_figure(passive: Recording, active: Recording, out_dir: Path,
                     options: ReportOptions, stem: str = 'psd_accel') -> FigureFile:
    """Welch PSDs of the three fuselage accelerations, passive and active (log-log).

    The PSDs are the analysis's (:attr:`Recording.stats`). Raises ReportError when a run
    has none (see :func:`has_psd`).
    """
    from matplotlib.ticker import LogLocator, NullLocator

    for rec in (passive, active):
        if not has_psd(rec):
            raise ReportError(f'{rec.run.path}: no PSD (samples not uniformly spaced)')
    segment_s = passive.stats.psd_segment_s
    fig, axes = _new_figure(len(PSD_SIGNALS), options)
    f_max = 0.0
    for ax, (key, label, unit) in zip(axes, PSD_SIGNALS):
        for rec, name, color in ((passive, PASSIVE_LABEL, 'C0'), (active, ACTIVE_LABEL, 'C3')):
            st = rec.stats.stats[key]
            keep = st.psd_freq_hz > 0.0
            ax.loglog(st.psd_freq_hz[keep], st.psd[keep], lw=0.8, color=color, label=name)
            f_max = max(f_max, float(st.psd_freq_hz[-1]))
        ax.yaxis.set_minor_locator(NullLocator())  # minor log ticks cost seconds to lay out
        ax.xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
        ax.set_ylabel(f'PSD ({unit})')
        ax.set_title(label, fontsize='medium')
        ax.grid(True, lw=0.3)
        ax.legend(loc='lower left', fontsize='small')
    axes[-1].set_xlabel('frequency (Hz)')
    axes[-1].set_xlim(1.0 / segment_s, min(100.0, f_max))
    fig.suptitle(f'PSD of the fuselage accelerations ({passive.describe()})')
    path = out_dir / f'{stem}.png'
    _save(fig, path, options.dpi)
    return FigureFile(path, None, f'Welch PSD of the fuselage accelerations after '
                      f'{passive.stats.settle_s:g} s ({segment_s:g} s Hann segments, 50 % '
                      'overlap, as `gear-hil analyze`), passive and active.', 'PSD')


def write_grade_figures(pairs: Mapping[str, tuple[Recording, Recording]], out_dir: Path,
                        options: ReportOptions) -> tuple[FigureFile, ...]:
    """Figures 11-13: one panel per scenario (label -> (passive, active) recordings)."""
    if not pairs:
        raise ValueError('write_grade_figures needs at least one scenario')
    out = []
    t0, t1 = _span(next(iter(pairs.values()))[0], options)
    for stem, number, title, signal, ylabel in GRADE_FIGURES:
        fig, axes = _new_figure(len(pairs), options)
        for ax, (label, (passive, active)) in zip(axes, pairs.items()):
            _overlay(ax, _window(passive[signal], t0, t1), _window(active[signal], t0, t1),
                     ylabel)
            ax.set_title(label, fontsize='medium')
        axes[-1].set_xlabel('time (s)')
        fig.suptitle(f'Figure {number} - {title}')
        path = out_dir / f'{stem}.png'
        _save(fig, path, options.dpi)
        out.append(FigureFile(path, number, f'{title} ({"; ".join(pairs)}), passive and '
                              f'active, {t0:g}-{t1:g} s.'))
    return tuple(out)


def write_pair_figures(passive: Recording, active: Recording, out_dir: Path,
                       options: ReportOptions) -> tuple[FigureFile, ...]:
    """Figures 3-10 and, when both runs have them, the acceleration PSDs of one pair."""
    figures = (write_runway_figure(passive, active, out_dir, options),
               *write_time_figures(passive, active, out_dir, options))
    if has_psd(passive) and has_psd(active):
        figures += (write_psd_figure(passive, active, out_dir, options),)
    return figures


def _fmt(v: float) -> str:
    return f'{v:.4g}'


def table_markdown(table: Sequence[TableRow]) -> str:
    """Return the comparison table as a markdown table."""
    lines = ['| response | passive RMS | active RMS | reduction |', '| --- | --- | --- | --- |']
    for row in table:
        lines.append(f'| {row.label} ({row.unit}) | {_fmt(row.passive)} | {_fmt(row.active)} '
                     f'| {row.reduction_pct:.1f} % |')
    return '\n'.join(lines)


def figures_markdown(figures: Sequence[FigureFile], relative_to: Path) -> str:
    """Markdown embedding each figure, path relative to ``relative_to``, with its caption."""
    import os

    parts = []
    for fig in figures:
        rel = Path(os.path.relpath(fig.path, relative_to)).as_posix()
        parts.append(f'![{fig.label}]({rel})\n\n*{fig.label}.* {fig.caption}')
    return '\n\n'.join(parts)


def _run_line(rec: Recording) -> str:
    cfg = rec.config
    if not cfg:
        return f'`{rec.run.path}`: no run configuration in the file'
    rw = cfg.get('runway') or {}
    keys = ('grade', 'speed_m_per_s', 'seed', 'tracks', 'coherence')
    runway = ', '.join(f'{k} {rw[k]}' for k in keys if k in rw)
    return f'`{rec.run.path}`: mode {cfg.get("mode", "?")}, runway {runway}'


def report_markdown(passive: Recording, active: Recording, table: Sequence[TableRow],
                    figures: Sequence[FigureFile], options: ReportOptions,
                    problems: Sequence[str], out_dir: Path) -> str:
    """Return the text of ``report.md``: the runs, the table and every figure."""
    lines = [f'# Passive vs active landing gear: {active.describe()}', '',
             f'- passive: {_run_line(passive)}', f'- active: {_run_line(active)}',
             f'- dt {active.dt_s * 1e3:g} ms, {active.duration_s:g} s recorded; RMS over '
             f'{options.settle_s:g}-{active.duration_s:g} s (gear_hil.analysis.signals of each '
             'file, as `gear-hil analyze --settle` gives it)']
    if has_psd(passive) and has_psd(active):
        lines.append(f'- PSD as `gear-hil analyze` computes it: '
                     f'{psd_settings(active.stats.psd_segment_s)}')
    else:
        lines.append('- no PSD figure: a recording\'s samples are not uniformly spaced (lost or '
                     'repeated messages)')
    lines.append('')
    if problems:
        lines += ['**Warning: the two runs are not comparable:** ' + '; '.join(problems) + '.',
                  '']
    lines += ['## RMS values (after the paper\'s Table 3)', '', table_markdown(table), '',
              'reduction = 100 (1 - active / passive); a negative reduction is an increase.',
              '', '## Figures', '', figures_markdown(figures, out_dir), '']
    return '\n'.join(lines)


def _write_text(path: Path, text: str) -> None:
    try:
        with open(path, 'x', encoding='utf-8') as f:
            f.write(text)
    except FileExistsError:
        raise ReportError(f'{path}: exists; reports never overwrite files') from None
    except OSError as exc:
        raise ReportError(f'{path}: cannot write: {exc.strerror or exc}') from None


def check_out_dir(out_dir: Path) -> None:
    """Raise ReportError unless ``out_dir`` is absent or an empty folder."""
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        what = 'is not empty' if out_dir.is_dir() else 'exists and is not a folder'
        raise ReportError(f'{out_dir} {what}; reports never overwrite files, choose a new '
                          'folder')


def default_out_dir(active_path: str | Path) -> Path:
    """``<active stem>-report`` next to the active recording."""
    active_path = Path(active_path)
    return active_path.with_name(f'{active_path.stem}-report')


def write_report(passive: str | Path | Run, active: str | Path | Run, out_dir: str | Path,
                 options: ReportOptions = ReportOptions(),
                 progress: Callable[[int, int], None] | None = None) -> Report:
    """Write the figures and ``report.md`` of two recordings into a new ``out_dir``.

    ``passive`` and ``active`` are paths (read with :func:`read_recording`) or runs
    already read.

    Raises
    ------
    ReportError
        ``out_dir`` is not new or empty, a recording is missing or unusable, ``settle_s``
        leaves no samples, or a file cannot be written.

    """
    from gear_hil.analysis.signals import Run

    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    steps = 6
    tick = progress or (lambda done, total: None)
    runs = []
    for i, run in enumerate((passive, active)):
        runs.append(run if isinstance(run, Run) else read_recording(run))
        tick(i + 1, steps)
    passive, active = (analysed(run, options.settle_s) for run in runs)
    problems = comparability(passive.run, active.run)
    table = recording_table(passive, active)
    tick(4, steps)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f'{out_dir}: cannot create: {exc.strerror or exc}') from None
    figures = write_pair_figures(passive, active, out_dir, options)
    tick(5, steps)
    markdown = out_dir / MARKDOWN_NAME
    _write_text(markdown, report_markdown(passive, active, table, figures, options, problems,
                                          out_dir))
    tick(steps, steps)
    return Report(out_dir, markdown, table, figures, problems)
