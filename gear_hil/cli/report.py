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

"""``gear-hil report``: passive vs active from recordings (gear_hil.analysis.report).

One active recording: the pair report. Several (``--active pid.mcap law.mcap``): one
report of the passive run against each, every figure overlaying them all, one column each.
A recording is an .mcap file or a rosbag2 bag folder (``--out DIR/`` of run and simulate).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
import sys

from gear_hil.analysis.report import (check_out_dir, default_out_dir, run_label,
                                      write_comparison, write_report)
from gear_hil.analysis.runs import read_recording, ReportError, ReportOptions
from gear_hil.bag.rosbag2 import recording_files
from gear_hil.base.errors import CommandLineError, ParameterError, RecordingFormatError
from gear_hil.base.progress import progress_bar

HELP = ('passive vs active from recordings (one or several active): Table 3 style table, '
        'figures after the paper, report.md')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil report`` to ``p``."""
    p.add_argument('--passive', required=True, metavar='A',
                   help='the passive recording (.mcap file or rosbag2 bag folder)')
    p.add_argument('--active', required=True, nargs='+', metavar='B',
                   help='the active recording, or several (e.g. the PID and a law): one report '
                   'of the passive run against each')
    p.add_argument('--out', metavar='DIR', help='new (or empty) folder for report.md and the '
                   'figures (default: <active stem>-report next to the active recording)')
    p.add_argument('--settle', type=float, help='initial time left out of the statistics, s '
                   '(default: the settle_s stored in the active recording, else 5)')
    p.add_argument('--window', type=float, default=10.0,
                   help='length of the plotted time histories, s (default 10, as the paper)')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def main(args: argparse.Namespace) -> int:
    """Handle ``gear-hil report``; returns the exit code."""
    paths = {'passive': _file('--passive', args.passive)}
    actives = [_file('--active', p) for p in args.active]
    if len(set(actives)) < len(actives):
        raise CommandLineError('--active: a recording given twice')
    out_dir = Path(args.out) if args.out else default_out_dir(
        actives[0], 'report' if len(actives) == 1 else 'comparison')
    try:
        check_out_dir(out_dir)
    except ReportError as exc:
        raise CommandLineError(f'--out: {exc}') from None
    try:
        options = ReportOptions(settle_s=5.0 if args.settle is None else args.settle,
                                window_s=args.window)
    except ParameterError as exc:
        flag = {'settle_s': '--settle', 'window_s': '--window'}.get(exc.field, exc.field)
        raise CommandLineError(f'{flag}: {exc.reason}') from None
    with progress_bar('report', args.quiet) as bar:
        tick = bar or (lambda done, total: None)
        passive = read_recording(paths['passive'])
        tick(1, 6)
        runs = [read_recording(p) for p in actives]
        tick(2, 6)
        if args.settle is None:  # the (first) active recording's own settling time, else 5 s
            try:
                options = replace(options, settle_s=runs[0].settle_s)
            except ParameterError as exc:
                raise ReportError(f'{actives[0]}: stored settle_s: {exc.reason}') from None
        if len(runs) == 1:
            report = write_report(passive, runs[0], out_dir, options, bar)
            head = f'passive {paths["passive"]} vs active {actives[0]}, RMS after ' \
                f'{options.settle_s:g} s'
            rows = [f'  {row.label:<28} {row.passive:12.6g} {row.active:12.6g} '
                    f'{row.reduction_pct:8.1f} %  [{row.unit}]' for row in report.table]
        else:
            labels = _labels(runs, actives)
            report = write_comparison(passive, dict(zip(labels, runs)), out_dir, options, bar)
            head = (f'passive {paths["passive"]} vs {", ".join(map(str, actives))}, RMS after '
                    f'{options.settle_s:g} s; reduction of each: ' + ', '.join(labels))
            rows = [f'  {row.label:<28} {row.passive:12.6g}'
                    + ''.join(f' {v:12.6g} {r:7.1f} %'
                              for v, r in zip(row.actives, row.reductions_pct))
                    + f'  [{row.unit}]' for row in report.table]
    if report.problems:
        print('gear-hil report: warning: the runs are not comparable: '
              + '; '.join(report.problems), file=sys.stderr)
    print(head)
    for line in rows:
        print(line)
    print(f'wrote {report.markdown} and {len(report.figures)} figures', file=sys.stderr)
    return 0


def _file(flag: str, name: str) -> Path:
    """Return the recording ``name``: an .mcap file or a rosbag2 bag folder."""
    path = Path(name)
    if path.is_dir():
        try:
            recording_files(path)
        except RecordingFormatError as exc:
            raise CommandLineError(f'{flag}: {exc}') from None
    elif not path.is_file():
        raise CommandLineError(f'{flag}: {path}: '
                               f'{"not a file" if path.exists() else "no such file"}')
    return path


def _labels(runs, paths) -> list[str]:
    """Each active run's label (its law, or pid); a label that repeats gets its file's stem."""
    labels = [run_label(r) for r in runs]
    return [f'{label} ({p.stem})' if labels.count(label) > 1 else label
            for label, p in zip(labels, paths)]
