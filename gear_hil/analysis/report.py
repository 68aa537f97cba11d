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

"""``gear-hil report``: passive against active from two recordings (pure: no rclpy).

Reads two MCAP recordings (``gear-hil simulate --out`` or ``gear-hil run``) and writes,
into a new folder, a table in the style of the paper's Table 3 (passive RMS, active RMS,
reduction; :func:`write_comparison`: one passive and several active runs, e.g. the PID and
a law, one RMS and reduction column each), PNG figures in the style of the paper's Figures
3-13 (gear_hil.analysis.figures) and ``report.md`` embedding both, with a table of each
run's controller state (contract v1.2, when recorded: per gear the shares of samples
saturated and at the safe position, the RMS of each term; :func:`controller_markdown`).

Each file is decoded once (:func:`gear_hil.analysis.runs.read_recording`); its RMS table
and its PSDs are those of :func:`gear_hil.analysis.signals.analyze`, so the table and the
PSDs equal what ``gear-hil analyze`` gives for the same recording and settling time.
Nothing is ever overwritten: the output folder must be new or empty, and every file is
opened in exclusive-creation mode.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping, Sequence, TYPE_CHECKING

from gear_hil.analysis.figures import FigureFile, has_psd, write_pair_figures
from gear_hil.analysis.rows import get, ROWS
from gear_hil.analysis.runs import (analysed, comparability, read_recording, Recording,
                                    ReportError, ReportOptions)
from gear_hil.base.tables import markdown_table
import numpy as np

if TYPE_CHECKING:
    from gear_hil.analysis.signals import Run

MARKDOWN_NAME = 'report.md'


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


def comparison_table(passive_rms: Mapping, active_rms: Mapping) -> tuple[TableRow, ...]:
    """Return the Table 3 style rows from two nested RMS tables (``Analysis.nested('rms')``)."""
    return tuple(TableRow(key, label, unit, float(get(passive_rms, key)),
                          float(get(active_rms, key))) for key, label, unit in ROWS)


def recording_table(passive: Recording, active: Recording) -> tuple[TableRow, ...]:
    """Return the comparison table of two analysed runs: the analysis's RMS of each."""
    return comparison_table(passive.stats.nested('rms'), active.stats.nested('rms'))


def _fmt(v: float) -> str:
    return f'{v:.4g}'


def table_markdown(table: Sequence[TableRow]) -> str:
    """Return the comparison table as a markdown table."""
    return markdown_table(
        ('response', 'passive RMS', 'active RMS', 'reduction'),
        [(f'{row.label} ({row.unit})', _fmt(row.passive), _fmt(row.active),
          f'{row.reduction_pct:.1f} %') for row in table])


def controller_markdown(runs: Sequence[tuple[str, Recording]]) -> str:
    """Return the controller state table of the runs that recorded one ('' if none does).

    One row per run and gear: the shares of samples saturated and at the safe position,
    then the RMS of every term of the law (``Analysis.controller``), with its unit.
    """
    from gear_hil.analysis.signals import term_unit

    rows = []
    for name, rec in runs:
        for gear, row in rec.stats.controller.items():
            shares = [row.get(f'{flag}_share') for flag in ('saturated', 'safe_position')]
            terms = [k[4:] for k in row if k.startswith('rms.')
                     and f'{k[4:]}_share' not in row]
            rows.append((name, gear, *('' if v is None else f'{100 * v:.1f} %' for v in shares),
                         ', '.join(f'{t} {_fmt(row[f"rms.{t}"])} {term_unit(t)}'
                                   for t in terms)))
    if not rows:
        return ''
    return markdown_table(('run', 'gear', 'saturated', 'safe position', 'RMS of each term'),
                          rows)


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
    law = f' (law {cfg["law"]})' if cfg.get('law') else ''  # a law other than the PID
    return f'`{rec.run.path}`: mode {cfg.get("mode", "?")}{law}, runway {runway}'


def report_markdown(passive: Recording, active: Recording, table: Sequence[TableRow],
                    figures: Sequence[FigureFile], options: ReportOptions,
                    problems: Sequence[str], out_dir: Path) -> str:
    """Return the text of ``report.md``: the runs, the table and every figure."""
    return _page(f'Passive vs active landing gear: {active.describe()}',
                 [('passive', passive), ('active', active)], active, table_markdown(table),
                 figures, options, problems, 'the two runs', out_dir)


def _page(title: str, runs: Sequence[tuple[str, Recording]], ref: Recording, table_md: str,
          figures: Sequence[FigureFile], options: ReportOptions, problems: Sequence[str],
          which: str, out_dir: Path) -> str:
    """Return a report page: the runs by name, ``ref``'s time grid, the table, the figures."""
    lines = [f'# {title}', '', *(f'- {name}: {_run_line(rec)}' for name, rec in runs),
             f'- dt {ref.dt_s * 1e3:g} ms, {ref.duration_s:g} s recorded; RMS over '
             f'{options.settle_s:g}-{ref.duration_s:g} s (gear_hil.analysis.signals of each '
             'file, as `gear-hil analyze --settle` gives it)']
    if all(has_psd(rec) for _, rec in runs):
        lines.append(f'- PSD as `gear-hil analyze` computes it: '
                     f'{psd_settings(ref.stats.psd_segment_s)}')
    else:
        lines.append("- no PSD figure: a recording's samples are not uniformly spaced (lost or "
                     'repeated messages)')
    lines.append('')
    if problems:
        lines += [f'**Warning: {which} are not comparable:** ' + '; '.join(problems) + '.', '']
    lines += ["## RMS values (after the paper's Table 3)", '', table_md, '',
              'reduction = 100 (1 - active / passive); a negative reduction is an increase.',
              '']
    state = controller_markdown(runs)
    if state:
        lines += ['## Controller state', '', "Each controller's published terms "
                  '(`/gear/<gear>/controller_state`) over the same window; a term is NaN '
                  'while the safety layer, not the law, decided the command.', '', state, '']
    lines += ['## Figures', '', figures_markdown(figures, out_dir), '']
    return '\n'.join(lines)


def _analysed_runs(runs: Sequence, options: ReportOptions, tick, steps: int
                   ) -> list[Recording]:
    """Return the runs (paths read with :func:`read_recording`, or runs) analysed, in order."""
    from gear_hil.analysis.signals import Run

    read = []
    for i, run in enumerate(runs):
        read.append(run if isinstance(run, Run) else read_recording(run))
        tick(i + 1, steps)
    return [analysed(run, options.settle_s) for run in read]


def _write_figures(passive: Recording, active, out_dir: Path,
                   options: ReportOptions) -> tuple[FigureFile, ...]:
    """Create ``out_dir`` and write the figures of the passive run against ``active``."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f'{out_dir}: cannot create: {exc.strerror or exc}') from None
    return write_pair_figures(passive, active, out_dir, options)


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


def default_out_dir(active_path: str | Path, suffix: str = 'report') -> Path:
    """``<active stem>-report`` (or another suffix) next to the active recording."""
    active_path = Path(active_path)
    return active_path.with_name(f'{active_path.stem}-{suffix}')


@dataclass(frozen=True)
class ComparisonRow:
    """One line of a comparison of several active runs: the passive RMS and each active's."""

    key: str
    label: str
    unit: str
    passive: float
    actives: tuple[float, ...]

    @property
    def reductions_pct(self) -> tuple[float, ...]:
        """100 (1 - active / passive) of each active run."""
        return tuple(float(reduction_pct(self.passive, a)) for a in self.actives)


@dataclass(frozen=True)
class Comparison:
    """What :func:`write_comparison` wrote: the labels of the active runs, in order."""

    out_dir: Path
    markdown: Path
    labels: tuple[str, ...]
    table: tuple[ComparisonRow, ...]
    figures: tuple[FigureFile, ...]
    problems: tuple[str, ...]


def run_label(rec: Recording | Run) -> str:
    """Return a run's name in a comparison: its law, ``pid`` (active, no law) or its mode."""
    run = getattr(rec, 'run', rec)
    cfg = run.config or {}
    if cfg.get('law'):
        return str(cfg['law'])
    return 'pid' if cfg.get('mode') == 'active' else str(cfg.get('mode') or Path(run.path).stem)


def comparison_rows(passive: Recording, actives: Sequence[Recording]
                    ) -> tuple[ComparisonRow, ...]:
    """Return the comparison table: the analysis's RMS of the passive run and of each active."""
    p_rms, a_rms = passive.stats.nested('rms'), [a.stats.nested('rms') for a in actives]
    return tuple(ComparisonRow(key, label, unit, float(get(p_rms, key)),
                               tuple(float(get(r, key)) for r in a_rms))
                 for key, label, unit in ROWS)


def comparison_markdown_table(labels: Sequence[str], table: Sequence[ComparisonRow]) -> str:
    """Return the comparison as a markdown table: passive, then each run's RMS and reduction."""
    head = ['response', 'passive RMS']
    for label in labels:
        head += [f'{label} RMS', f'{label} reduction']
    rows = []
    for row in table:
        cells = [f'{row.label} ({row.unit})', _fmt(row.passive)]
        for value, red in zip(row.actives, row.reductions_pct):
            cells += [_fmt(value), f'{red:.1f} %']
        rows.append(cells)
    return markdown_table(head, rows)


def write_comparison(passive: str | Path | Run, actives: Mapping[str, str | Path | Run],
                     out_dir: str | Path, options: ReportOptions = ReportOptions(),
                     progress: Callable[[int, int], None] | None = None) -> Comparison:
    """Write one report of a passive run against several active runs (label -> run).

    The same files as :func:`write_report` (every figure overlays every run), with one RMS
    and reduction column per active run, in the order given.

    Raises
    ------
    ReportError
        As :func:`write_report`; or no active run, or a label given twice.

    """
    if not actives:
        raise ReportError('a comparison needs at least one active run')
    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    steps = len(actives) + 4
    tick = progress or (lambda done, total: None)
    passive_rec, *active_recs = _analysed_runs((passive, *actives.values()), options, tick,
                                               steps)
    labels = tuple(actives)
    problems = tuple(f'{label}: {p}' for label, rec in zip(labels, active_recs)
                     for p in comparability(passive_rec.run, rec.run))
    table = comparison_rows(passive_rec, active_recs)
    tick(steps - 2, steps)
    figures = _write_figures(passive_rec, dict(zip(labels, active_recs)), out_dir, options)
    tick(steps - 1, steps)
    markdown = out_dir / MARKDOWN_NAME
    _write_text(markdown, _page(
        f'Passive vs {", ".join(labels)}: {passive_rec.describe()}',
        [('passive', passive_rec), *zip(labels, active_recs)], passive_rec,
        comparison_markdown_table(labels, table), figures, options, problems, 'the runs',
        out_dir))
    tick(steps, steps)
    return Comparison(out_dir, markdown, labels, table, figures, problems)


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
    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    steps = 6
    tick = progress or (lambda done, total: None)
    passive, active = _analysed_runs((passive, active), options, tick, steps)
    problems = comparability(passive.run, active.run)
    table = recording_table(passive, active)
    tick(4, steps)
    figures = _write_figures(passive, active, out_dir, options)
    tick(5, steps)
    markdown = out_dir / MARKDOWN_NAME
    _write_text(markdown, report_markdown(passive, active, table, figures, options, problems,
                                          out_dir))
    tick(steps, steps)
    return Report(out_dir, markdown, table, figures, problems)
