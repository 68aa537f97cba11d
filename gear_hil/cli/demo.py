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

"""``gear-hil demo``: passive and active on the same runways, beside the paper's values."""

from __future__ import annotations

import argparse

from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.base.errors import CommandLineError
from gear_hil.base.progress import progress_bar
from gear_hil.cli.api import (add_controller_options, add_run_options, config_from_args,
                              law_from_args)
from gear_hil.sim.simulate import simulate

HELP = 'grade D at 18 m/s, passive then active, vs the paper'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil demo`` to ``parser``."""
    add_run_options(parser)
    parser.add_argument('--seeds', type=int, default=1,
                        help='run this many seeds (seed, seed+1, ...) and show mean +/- sd')
    add_controller_options(parser)


def main(args: argparse.Namespace) -> int:
    """Passive and active on the same runways, side by side with the paper."""
    from gear_hil.analysis import published as paper
    from gear_hil.analysis.report import reduction_pct
    import numpy as np

    n = args.seeds
    if n < 1:
        raise CommandLineError(f'--seeds: must be >= 1, got {n}')
    per_run = {}
    active, law = law_from_args(args, config_from_args(args, 'active'))
    name = 'pid' if law is None else law.name
    for mode, config in (('passive', active.replace(mode='passive')), ('active', active)):
        label = mode if mode == 'passive' else f'{mode} ({name})'
        with progress_bar(f'demo {label}', args.quiet) as bar:
            res = simulate(config, batch=None if n == 1 else n, progress=bar, law=law)
        per_run[mode] = res.rms(reduce=None)
    rp = config.runway
    seeds = f'seed {rp.seed}' if n == 1 else f'seeds {rp.seed}..{rp.seed + n - 1} (mean +/- sd)'
    print(f'grade {rp.grade} at {rp.speed_m_per_s:g} m/s, {seeds}, RMS over '
          f'{config.settle_s:g}-{config.duration_s:g} s (dt {config.dt_s * 1e3:g} ms), '
          f'passive and active ({name}) on the same runway')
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
