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

"""``gear-hil paper``: the studies of gear_hil.analysis.study and law_study, to docs/results.md."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
import sys
import tempfile

from gear_hil.base.errors import CommandLineError
from gear_hil.base.progress import progress_bar
from gear_hil.cli.api import sim_config

DEFAULT_OUT = Path('docs/results.md')
DEFAULT_FIGURES = Path('docs/figures')

HELP = ('every scenario of the paper over N seeds, with the sensitivity sweep, every built-in '
        'law, its robustness and the valve sizing, and figures, to docs/results.md')


def command_line(args: argparse.Namespace) -> str:
    """Return the command that reproduces this run (non-default options only, plus --seeds)."""
    parts = ['gear-hil paper', f'--seeds {args.seeds}']
    for flag, value, default in (('--duration', args.duration, 30.0),
                                 ('--settle', args.settle, 5.0), ('--dt', args.dt, 0.001),
                                 ('--params', args.params, None),
                                 ('--out', args.out, str(DEFAULT_OUT)),
                                 ('--figures', args.figures, str(DEFAULT_FIGURES))):
        if value is not None and value != default:
            parts.append(f'{flag} {value:g}' if isinstance(value, float) else f'{flag} {value}')
    if getattr(args, 'no_laws', False):
        parts.append('--no-laws')
    return ' '.join(parts)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil paper`` to ``p``."""
    p.add_argument('--seeds', type=int, default=10, help='runs per scenario and mode, seeds '
                   '0..N-1 (default 10)')
    p.add_argument('--out', default=str(DEFAULT_OUT), metavar='FILE.md',
                   help=f'page to write (default {DEFAULT_OUT}); replaced only if it starts '
                   'with the generated-by marker line, or with --force')
    p.add_argument('--figures', default=str(DEFAULT_FIGURES), metavar='DIR',
                   help=f'folder for the PNG figures (default {DEFAULT_FIGURES})')
    p.add_argument('--force', action='store_true',
                   help='replace the page and figures even without the marker line')
    p.add_argument('--duration', type=float, default=30.0, help='simulated time, s (default 30)')
    p.add_argument('--settle', type=float, default=5.0,
                   help='initial time left out of the statistics, s (default 5)')
    p.add_argument('--dt', type=float, default=0.001, help='step, s (default 0.001)')
    p.add_argument('--params', metavar='FILE',
                   help='YAML with airframe / actuator / controller / runway sections')
    p.add_argument('--no-laws', action='store_true',
                   help='leave out the laws section (every built-in law, robustness, valve '
                   "sizing): the paper's PID only")
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def main(args: argparse.Namespace) -> int:
    """Handle ``gear-hil paper``; returns the exit code."""
    # Here, not at the top: scipy.signal (ISO 2631) would load for every gear-hil verb.
    from gear_hil.analysis.iso2631 import WK
    from gear_hil.analysis.law_study import law_study_units, run_law_study
    from gear_hil.analysis.paper_figures import SIZING_FIGURE, write_figures
    from gear_hil.analysis.paper_page import check_targets, replace_file, results_markdown
    from gear_hil.analysis.runs import ReportOptions
    from gear_hil.analysis.study import FACTORS, run_study, SCENARIOS, SWEEP

    if args.seeds < 1:
        raise CommandLineError(f'--seeds: must be >= 1, got {args.seeds}')
    laws = not args.no_laws
    if laws and not args.dt < 1.0 / (2.0 * WK.f2_hz):
        raise CommandLineError(
            f'--dt: the laws section weights the bounce acceleration with ISO 2631-1 Wk, '
            f'which needs a sample rate above {2.0 * WK.f2_hz:g} Hz (dt below '
            f'{1e3 / (2.0 * WK.f2_hz):g} ms), got {args.dt:g} s; or pass --no-laws')
    out, figures_dir = Path(args.out), Path(args.figures)
    check_targets(out, figures_dir, args.force)
    base = sim_config(args.params, 'active', args.dt, args.duration, args.settle, grade='D',
                      speed=18.0, seed=0)
    options = ReportOptions(settle_s=base.settle_s)
    later = 2 * len(SCENARIOS) + 1 + (law_study_units() if laws else 0)
    with progress_bar('paper', args.quiet) as bar:
        study = run_study(base, args.seeds, bar, extra_units=later, ride=laws)
        done = [2 * len(SCENARIOS) + len(SWEEP) * (len(FACTORS) - 1)]
        total = done[0] + later

        def tick() -> None:
            done[0] += 1
            if bar is not None:
                bar(done[0], total)

        law_study = run_law_study(study, tick) if laws else None
        with tempfile.TemporaryDirectory(prefix='gear-hil-figures-') as staging:
            staged = write_figures(study, Path(staging), options, tick, law_study)
            check_targets(out, figures_dir, args.force)  # again: the study took a while
            figures_dir.mkdir(exist_ok=True)
            figures = []
            for fig in staged:
                target = figures_dir / fig.path.name
                replace_file(target, fig.path.read_bytes())
                figures.append(replace(fig, path=target))
    text = results_markdown(study, figures, out.parent, command_line(args), law_study)
    replace_file(out, text.encode('utf-8'))
    stale = figures_dir / f'{SIZING_FIGURE}.png'
    if law_study is None and (stale.exists() or stale.is_symlink()):
        stale.unlink()  # ours (check_targets): the page just written does not embed it
    print(f'wrote {out} and {len(figures)} figures in {figures_dir}', file=sys.stderr)
    return 0
