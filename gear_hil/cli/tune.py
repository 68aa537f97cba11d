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

"""``gear-hil tune``: the Ziegler-Nichols ultimate-gain procedure, or a law's gains searched.

Without ``--controller``: prints, per gear, the ultimate gain kcr and period Tcr from the
simulated experiment and from the linear (describing-function) prediction, the ZN gains,
and the paper's gains beside them (:mod:`gear_hil.sim.tuning`). With ``--controller NAME``:
searches that law's gains on the batched offline simulator (:mod:`gear_hil.sim.law_tuning`)
and prints a ``--controller-params`` file, its findings as comments.
"""

from __future__ import annotations

import argparse
import json
import sys

from gear_hil.base.errors import CommandLineError

GEAR_CHOICES = ('nose', 'left_main', 'right_main', 'all')
SECTIONS = ('airframe', 'actuator', 'controller', 'tuning')


HELP = "Ziegler-Nichols ultimate gain per gear, vs the paper; or a law's gains searched"
#: Defaults of the law search (--controller).
LAW_DEFAULTS = {'duration': 10.0, 'settle': 2.0, 'seeds': 4, 'evaluations': 40,
                'objective': 'bounce', 'valve_gain_margin': 0.2}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil tune`` to ``p``."""
    p.add_argument('--gear', choices=GEAR_CHOICES, default='all',
                   help='gear to tune (default all three)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--params', metavar='FILE',
                   help='YAML with airframe / actuator / controller / tuning sections (with '
                   '--controller: airframe / actuator / runway)')
    p.add_argument('--dt', type=float, help='plant step and controller period, s '
                   '(default 0.001)')
    p.add_argument('--amplitude', type=float, metavar='FRACTION',
                   help='stated spool amplitude as a fraction of the travel, 0..1 (default 1)')
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    law = p.add_argument_group("searching a law's gains (--controller NAME)")
    law.add_argument('--controller', metavar='NAME',
                     help="search this law's TUNABLE gains instead (docs/controllers.md)")
    law.add_argument('--controller-params', metavar='FILE.yaml',
                     help="the law's other parameters (nose, left_main, right_main, all_gears)")
    law.add_argument('--grade', choices=['A', 'B', 'C', 'D', 'E'], help='runway grade (D)')
    law.add_argument('--speed', type=float, help='taxi speed, m/s (18)')
    law.add_argument('--objective', choices=['bounce', 'wk', 'balanced'],
                     help='minimise RMS bounce acceleration, its ISO 2631 Wk-weighted RMS, '
                     'or the mean of bounce, pitch and roll (ratios to passive; default bounce)')
    law.add_argument('--seeds', type=int, help='runways per evaluation (seed, seed+1, ...; '
                     'default 4)')
    law.add_argument('--seed', type=int, help='first runway seed (default 0)')
    law.add_argument('--duration', type=float, help='simulated time per run, s (default 10)')
    law.add_argument('--settle', type=float, help='initial time left out, s (default 2)')
    law.add_argument('--evaluations', type=int, help='objective evaluations at most (40)')
    law.add_argument('--valve-gain-margin', type=float, metavar='FRACTION',
                     help='every candidate must be stable with the valve this much stronger '
                     'and weaker than modelled (default 0.2)')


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

    if args.controller is not None:
        return tune_law_main(args)
    law_only = [f'--{k.replace("_", "-")}' for k in ('controller_params', 'grade', 'speed',
                                                     'objective', 'seeds', 'seed', 'duration',
                                                     'settle', 'evaluations',
                                                     'valve_gain_margin')
                if getattr(args, k) is not None]
    if law_only:
        raise CommandLineError(f'{law_only[0]} needs --controller (it sets the law search)')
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


def _wk_ratio(passive, active) -> float:
    """Mean over seeds of active / passive ISO 2631-1 Wk-weighted RMS bounce acceleration."""
    from gear_hil.analysis.study import wk_bounce_rms
    import numpy as np

    return float(np.mean(wk_bounce_rms(active) / wk_bounce_rms(passive)))


def tune_law_main(args: argparse.Namespace) -> int:
    """Search a law's gains; print the --controller-params YAML with its findings."""
    from gear_hil.base.progress import progress_bar
    from gear_hil.cli.api import law_from_args, sim_config
    from gear_hil.sim.law_tuning import tune_law, tunable

    if args.gear != 'all' or args.amplitude is not None:
        raise CommandLineError('--gear and --amplitude belong to Ziegler-Nichols tuning, '
                               'not to --controller')
    if args.controller == 'pid':
        raise CommandLineError('--controller pid: the PID is tuned by Ziegler-Nichols '
                               '(gear-hil tune without --controller)')
    opt = {k: LAW_DEFAULTS[k] if getattr(args, k) is None else getattr(args, k)
           for k in LAW_DEFAULTS}
    for flag in ('seeds', 'evaluations'):
        if opt[flag] < 1:
            raise CommandLineError(f'--{flag}: must be >= 1, got {opt[flag]}')
    if not 0.0 <= opt['valve_gain_margin'] < 1.0:
        raise CommandLineError(f'--valve-gain-margin: must be in [0, 1), got '
                               f'{opt["valve_gain_margin"]:g}')
    config = sim_config(args.params, 'active', 0.001 if args.dt is None else args.dt,
                        opt['duration'], opt['settle'], grade=args.grade, speed=args.speed,
                        seed=args.seed)
    config, law = law_from_args(args, config)
    if law is None:  # the PID by another name (module:Class of PidLaw)
        raise CommandLineError(f'--controller {args.controller}: the PID is tuned by '
                               'Ziegler-Nichols (gear-hil tune without --controller)')
    tunable(law.spec)  # a law with nothing sound to search fails before any run
    wk = opt['objective'] == 'wk'
    with progress_bar(f'tune {law.name}', args.quiet) as bar:
        result = tune_law(config, law.spec, law.params.to_dict(), opt['objective'],
                          opt['seeds'], opt['evaluations'], opt['valve_gain_margin'],
                          score=_wk_ratio if wk else None, keep=wk, progress=bar)
    rp = config.runway
    margin = f'the valve as modelled and +/-{100 * opt["valve_gain_margin"]:g} %'
    if not result.stable:
        print(f'gear-hil tune: no candidate was stable with {margin} in '
              f'{result.evaluations} evaluations; nothing to use', file=sys.stderr)
    if args.json:
        print(json.dumps({
            'law': result.law, 'objective': result.objective, 'stable': result.stable,
            'grade': rp.grade, 'speed_m_per_s': rp.speed_m_per_s, 'first_seed': rp.seed,
            'seeds': result.seeds, 'duration_s': config.duration_s,
            'settle_s': config.settle_s, 'valve_gain_margin': opt['valve_gain_margin'],
            'evaluations': result.evaluations, 'start': result.start, 'best': result.best,
            'start_ratio': _or_none(result.start_value), 'best_ratio': _or_none(result.best_value),
            'law_params': result.setup.params.to_dict() if result.stable else None}, indent=2))
        return 0 if result.stable else 1
    plural = 's' if result.seeds > 1 else ''
    print(f'# gear-hil tune --controller {law.name}: objective {result.objective} (ratio to '
          f'passive, lower is better), grade {rp.grade} at {rp.speed_m_per_s:g} m/s, '
          f'{result.seeds} seed{plural} from {rp.seed}, {config.duration_s:g} s runs')
    if not result.stable:
        return 1
    print(f'# start {_ratio(result.start_value)}, best {_ratio(result.best_value)} after '
          f'{result.evaluations} evaluations; the best is stable with {margin}')
    shared = '(its one set)' if result.setup.spec.centralised else '(every gear)'
    print(f'# tuned: {", ".join(f"{k} {v:.6g}" for k, v in result.best.items())} '
          f'{shared}; the other parameters as given')
    print(result.yaml_block(), end='')
    return 0


def _or_none(value: float) -> float | None:
    from gear_hil.sim.law_tuning import PENALTY

    return value if value < PENALTY else None


def _ratio(value: float) -> str:
    from gear_hil.sim.law_tuning import PENALTY

    if value >= PENALTY:
        return 'unstable'
    change = 100.0 * (1.0 - value)
    return f'{value:.4f} ({abs(change):.1f} % {"lower" if change >= 0 else "higher"} than passive)'
