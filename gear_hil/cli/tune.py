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

"""``gear-hil tune``: the Ziegler-Nichols ultimate-gain procedure on the model, per gear.

Prints, per gear, the ultimate gain kcr and period Tcr from the simulated experiment and
from the linear (describing-function) prediction, the ZN gains, and the paper's gains
beside them. The procedure is in :mod:`gear_hil.sim.tuning`; this module is the CLI shell.
"""

from __future__ import annotations

import argparse
import json

GEAR_CHOICES = ('nose', 'left_main', 'right_main', 'all')
SECTIONS = ('airframe', 'actuator', 'controller', 'tuning')


HELP = 'Ziegler-Nichols ultimate gain per gear, vs the paper'


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil tune`` to ``p``."""
    p.add_argument('--gear', choices=GEAR_CHOICES, default='all',
                   help='gear to tune (default all three)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--params', metavar='FILE',
                   help='YAML with airframe / actuator / controller / tuning sections')
    p.add_argument('--dt', type=float, help='plant step and controller period, s '
                   '(default 0.001)')
    p.add_argument('--amplitude', type=float, metavar='FRACTION',
                   help='stated spool amplitude as a fraction of the travel, 0..1 (default 1)')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def tune_config(args: argparse.Namespace):
    """Build the validated :class:`~gear_hil.sim.tuning.TuneConfig` from parsed options."""
    from gear_hil.base.errors import ParameterError
    from gear_hil.base.params import from_mapping, load_sections
    from gear_hil.sim.tuning import TuneConfig

    data = load_sections(args.params, SECTIONS)
    tuning = dict(data.get('tuning') or {})
    if args.amplitude is not None:
        tuning['spool_amplitude_fraction'] = args.amplitude
    mapping = {'plant': {k: data[k] for k in ('airframe', 'actuator') if k in data},
               'tuning': tuning}
    if 'controller' in data:
        mapping['controller'] = data['controller']
    if args.dt is not None:
        mapping['dt_s'] = args.dt
    try:
        return from_mapping(TuneConfig, mapping)
    except ParameterError as exc:
        if exc.field == 'tuning.spool_amplitude_fraction' and args.amplitude is not None:
            raise ParameterError('', f'--amplitude: {exc.reason}') from None
        raise


def _gains_line(label: str, g, note: str = '') -> str:
    return f'  {label:<18} {g.kp:12.5g} {g.ki_per_s:12.5g} {g.kd_s:12.5g}{note}'


def _method_line(label: str, r) -> str:
    extra = (f'   ratio/cycle {r.ratio_per_cycle:.4f}, {r.trials} trials'
             if r.method == 'simulation' else '')
    return (f'  {label:<13} {r.kcr:10.5g} {r.tcr_s * 1e3:10.3f} ms '
            f'{r.spool_amplitude_m * 1e3:9.4g} mm {r.loop_stiffness_n_per_m:12.4g} N/m{extra}')


def print_table(table) -> None:
    """Print the per-gear text report of a :class:`~gear_hil.sim.tuning.TuningTable`."""
    from gear_hil.sim.tuning import zn_implied

    cfg = table.config
    tp = cfg.tuning
    print(f'Ziegler-Nichols ultimate gain on the model: ki = kd = 0, the other gears passive, '
          f'no runway, dt {cfg.dt_s * 1e3:g} ms; kick: first spool command '
          f'{tp.spool_amplitude_fraction:g} x travel')
    for g in table.gears:
        sim, lin = g.simulation, g.linear
        print(f'{g.gear}')
        print(f'  {"method":<13} {"kcr":>10} {"Tcr":>13} {"spool amp.":>12} '
              f'{"loop stiffness":>16}')
        print(_method_line('simulation', sim))
        print(_method_line('linear (DF)', lin))
        print(f'  {"gains":<18} {"kp":>12} {"ki (1/s)":>12} {"kd (s)":>12}')
        zn = sim.zn
        print(_gains_line('ZN P   (sim)', zn.p))
        print(_gains_line('ZN PI  (sim)', zn.pi))
        print(_gains_line('ZN PID (sim)', zn.pid))
        print(_gains_line('ZN PID (linear)', lin.zn.pid))
        imp = zn_implied(g.paper)
        print(_gains_line('paper PID', g.paper,
                          f'   as ZN: kcr {imp.kcr:.4g}, Tcr {imp.tcr_from_ki_s:.4g} s (from ki)'
                          f' / {imp.tcr_from_kd_s:.4g} s (from kd)'))
    print('kcr falls as 1/amplitude (the valve force is K l|l|); the loop stiffness kcr N(A) '
          'is amplitude-free. Discussion: docs/model.md, "Ziegler-Nichols tuning on the model".')


def main(args: argparse.Namespace) -> int:
    """Run ``gear-hil tune``; returns the exit code."""
    from gear_hil.base.gears import GEARS
    from gear_hil.base.progress import progress_bar
    from gear_hil.sim.tuning import tune

    config = tune_config(args)
    gears = GEARS if args.gear == 'all' else (args.gear,)
    with progress_bar('tune', args.quiet) as bar:
        table = tune(config, gears, progress=bar)
    if args.json:
        doc = table.to_dict()
        doc['units'] = {'kcr': 'm/m', 'tcr_s': 's', 'spool_amplitude_m': 'm',
                        'strut_amplitude_m': 'm', 'loop_stiffness_n_per_m': 'N/m',
                        'kp': 'm/m', 'ki_per_s': '1/s', 'kd_s': 's'}
        print(json.dumps(doc, indent=2))
        return 0
    print_table(table)
    return 0
