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

"""``gear-hil report``: passive vs active from two recordings (gear_hil.analysis.report)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
import sys

from gear_hil.analysis.report import check_out_dir, default_out_dir, write_report
from gear_hil.analysis.runs import read_recording, ReportError, ReportOptions
from gear_hil.base.errors import CommandLineError, ParameterError
from gear_hil.base.progress import progress_bar

HELP = ('passive vs active from two recordings: Table 3 style table, figures after the paper, '
        'report.md')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil report`` to ``p``."""
    p.add_argument('--passive', required=True, metavar='A.mcap', help='the passive recording')
    p.add_argument('--active', required=True, metavar='B.mcap', help='the active recording')
    p.add_argument('--out', metavar='DIR', help='new (or empty) folder for report.md and the '
                   'figures (default: <active stem>-report next to the active file)')
    p.add_argument('--settle', type=float, help='initial time left out of the statistics, s '
                   '(default: the settle_s stored in the active recording, else 5)')
    p.add_argument('--window', type=float, default=10.0,
                   help='length of the plotted time histories, s (default 10, as the paper)')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def main(args: argparse.Namespace) -> int:
    """Handle ``gear-hil report``; returns the exit code."""
    paths = {}
    for flag in ('passive', 'active'):
        path = Path(getattr(args, flag))
        if not path.is_file():
            raise CommandLineError(f'--{flag}: {path}: '
                                   f'{"not a file" if path.exists() else "no such file"}')
        paths[flag] = path
    out_dir = Path(args.out) if args.out else default_out_dir(paths['active'])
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
        active = read_recording(paths['active'])
        tick(2, 6)
        if args.settle is None:  # the active recording's own settling time, else 5 s
            try:
                options = replace(options, settle_s=active.settle_s)
            except ParameterError as exc:
                raise ReportError(f'{paths["active"]}: stored settle_s: '
                                  f'{exc.reason}') from None
        report = write_report(passive, active, out_dir, options, bar)
    if report.problems:
        print('gear-hil report: warning: the runs are not comparable: '
              + '; '.join(report.problems), file=sys.stderr)
    print(f'passive {paths["passive"]} vs active {paths["active"]}, RMS after '
          f'{options.settle_s:g} s')
    for row in report.table:
        print(f'  {row.label:<28} {row.passive:12.6g} {row.active:12.6g} '
              f'{row.reduction_pct:8.1f} %  [{row.unit}]')
    print(f'wrote {report.markdown} and {len(report.figures)} figures', file=sys.stderr)
    return 0
