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

"""``gear-hil analyze RUN``: the statistics table of a recording, as text, JSON, CSV or markdown.

RUN is an ``.mcap`` file or a rosbag2 directory. The JSON has the keys of ``gear-hil
simulate --json`` (``rms``, ``units``, ``config``: the configuration stored in the
recording) plus ``peak``, ``crest``, ``psd_peak_hz``, ``iso2631`` and ``analysis`` (what was
read and how), and ``controller_state`` (per gear: the RMS of each term of its controller
state, the shares of samples saturated and at the safe position; contract v1.2, when
recorded). CSV and markdown print one row per response. Also :func:`bench_lines`, the
``gear-hil bench --analysis FILE`` measurement.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math

from gear_hil.cli.api import analyse

#: Units of the ISO 2631-1 metrics per input unit.
_ISO_UNITS = {'m/s^2': {'rms': 'm/s^2', 'vdv': 'm/s^1.75', 'mtvv': 'm/s^2', 'peak': 'm/s^2'},
              'rad/s^2': {'rms': 'rad/s^2', 'vdv': 'rad/s^1.75', 'mtvv': 'rad/s^2',
                          'peak': 'rad/s^2'}}
_COLUMNS = ('response', 'unit', 'rms', 'peak', 'crest', 'psd_peak_hz', 'iso_weighting',
            'iso_rms', 'iso_vdv', 'iso_mtvv')


HELP = 'statistics of a recording: RMS, peak, crest, PSD, ISO 2631-1 ride comfort'


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil analyze`` to ``p``."""
    p.add_argument('run', metavar='RUN', help='an .mcap file or a rosbag2 directory')
    out = p.add_mutually_exclusive_group()
    out.add_argument('--json', action='store_true', help='print one JSON object')
    out.add_argument('--csv', action='store_true', help='print CSV, one row per response')
    out.add_argument('--markdown', action='store_true',
                     help='print a markdown table, one row per response')
    p.add_argument('--settle', type=float, metavar='S',
                   help="initial time left out, s (default: the run's own settle_s, else 5)")
    p.add_argument('--partial', action='store_true',
                   help='analyse a recording without its footer (writer killed or file cut)')
    p.add_argument('--no-controller-state', dest='controller_state', action='store_false',
                   help='leave out the controller state topics (faster on a long recording)')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def _finite(value):
    return None if isinstance(value, float) and not math.isfinite(value) else value


def document(run, table) -> dict:
    """Return the JSON document of an analysed run (``run``: Run, ``table``: Analysis)."""
    from gear_hil.analysis.rows import ROWS
    from gear_hil.analysis.signals import RESPONSES

    def clean(tree):
        if isinstance(tree, dict):
            return {k: clean(v) for k, v in tree.items()}
        return _finite(tree)

    iso = {}
    for key, c in table.comfort.items():
        iso[key] = {**{k: _finite(v) for k, v in c.as_dict().items()},
                    'units': _ISO_UNITS[run.signals[key].unit]}
    first = next(iter(table.stats.values()))
    return {
        'rms': clean(table.nested('rms')),
        'units': {k: u for k, _, u in ROWS},
        'config': dict(run.config) if run.config is not None else {},
        'peak': clean(table.nested('peak')),
        'crest': clean(table.nested('crest')),
        'psd_peak_hz': clean(table.nested('psd_peak_hz')),
        'iso2631': iso,
        'controller_state': {g: controller_state_doc(run, g, row)
                             for g, row in table.controller.items()},
        'analysis': {
            'recording': str(run.path), 'finished': run.finished,
            'settle_s': table.settle_s, 'sample_rate_hz': _finite(table.fs_hz),
            'samples': first.n,
            'units': {k: run.signals[name].unit for k, name in RESPONSES.items()
                      if k in table.stats},
            'psd': {'method': 'scipy.signal.welch', 'window': 'hann',
                    'segment_s': table.psd_segment_s, 'overlap': 0.5,
                    'mean_removed': 'of the whole analysed window'},
            'iso2631_note': table.comfort_note,
            'decoders': {t: dict(d) for t, d in run.decoders.items()},
        },
    }


def controller_state_doc(run, gear: str, row) -> dict:
    """Return one gear's controller state statistics: ``rms`` and ``units`` per term, shares."""
    from gear_hil.analysis.signals import controller_signal

    terms = [k[4:] for k in row if k.startswith('rms.')]
    return {'samples': row['samples'],
            'rms': {t: _finite(row[f'rms.{t}']) for t in terms},
            'units': {t: run.signals[controller_signal(gear, t)].unit for t in terms},
            **{k: _finite(v) for k, v in row.items() if k.endswith('_share')}}


def rows(run, table) -> list[dict]:
    """One row per response: the table of CSV and markdown output."""
    out = []
    for key, st in table.stats.items():
        c = table.comfort.get(key)
        out.append({'response': key, 'unit': st.unit, 'rms': st.rms, 'peak': st.peak,
                    'crest': st.crest, 'psd_peak_hz': st.psd_peak_hz,
                    'iso_weighting': c.weighting if c else '',
                    'iso_rms': c.rms if c else None, 'iso_vdv': c.vdv if c else None,
                    'iso_mtvv': c.mtvv if c else None})
    return out


def _fmt(value) -> str:
    if value is None:
        return ''
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else f'{value:.6g}'
    return str(value)


def markdown(run, table) -> str:
    """Return the table as markdown, after one line naming the run and the window."""
    lines = [f'{run.path}: after {table.settle_s:g} s, '
             + (f'{table.fs_hz:g} Hz' if table.fs_hz else 'non-uniform samples')
             + (f'; ISO 2631-1: {table.comfort_note}' if table.comfort_note else ''), '',
             '| ' + ' | '.join(_COLUMNS) + ' |',
             '| ' + ' | '.join('---' if c in ('response', 'unit', 'iso_weighting') else '---:'
                               for c in _COLUMNS) + ' |']
    for row in rows(run, table):
        lines.append('| ' + ' | '.join(_fmt(row[c]) for c in _COLUMNS) + ' |')
    return '\n'.join(lines)


def text(run, table) -> str:
    """Return a plain table for the terminal, like ``gear-hil simulate``'s."""
    lines = [f'{run.path}: statistics after {table.settle_s:g} s'
             + (f', {table.fs_hz:g} Hz' if table.fs_hz else '')]
    lines.append(f'  {"response":<26} {"rms":>12} {"peak":>12} {"crest":>7} {"PSD peak":>9}')
    for row in rows(run, table):
        lines.append(f'  {row["response"]:<26} {_fmt(row["rms"]):>12} {_fmt(row["peak"]):>12} '
                     f'{_fmt(row["crest"]):>7} {_fmt(row["psd_peak_hz"]):>6} Hz  [{row["unit"]}]')
    if table.comfort:
        lines.append('  ISO 2631-1 (weighted):      rms          VDV         MTVV')
        for key, c in table.comfort.items():
            units = _ISO_UNITS[run.signals[key].unit]
            lines.append(f'  {key + " (" + c.weighting + ")":<26} {_fmt(c.rms):>12} '
                         f'{_fmt(c.vdv):>12} {_fmt(c.mtvv):>12}  [{units["rms"]}, '
                         f'{units["vdv"]}]')
    else:
        lines.append(f'  ISO 2631-1: not computed ({table.comfort_note})')
    for gear, row in table.controller.items():
        doc = controller_state_doc(run, gear, row)
        shares = ', '.join(f'{k} {_fmt(v)}' for k, v in doc.items() if k.endswith('_share'))
        lines.append(f'  controller state {gear} ({shares}), rms:')
        lines.append('    ' + ', '.join(f'{t} {_fmt(v)} {doc["units"][t]}'
                                        for t, v in doc['rms'].items()
                                        if f'{t}_share' not in doc))
    return '\n'.join(lines)


def _csv(run, table) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=_COLUMNS, lineterminator='\n')
    writer.writeheader()
    for row in rows(run, table):
        writer.writerow({k: _fmt(v) for k, v in row.items()})
    return buf.getvalue().rstrip('\n')


def main(args: argparse.Namespace) -> int:
    """Print the statistics table of one recording."""
    from gear_hil.base.errors import CommandLineError
    from gear_hil.base.progress import progress_bar

    if args.settle is not None and not (math.isfinite(args.settle) and args.settle >= 0):
        raise CommandLineError(f'--settle: must be a finite number >= 0, got {args.settle:g}')
    with progress_bar('analyze', args.quiet) as bar:
        loaded, table = analyse(args.run, args.settle, args.partial, bar,
                                args.controller_state)
    if args.json:
        print(json.dumps(document(loaded, table), indent=2, allow_nan=False))
    elif args.csv:
        print(_csv(loaded, table))
    elif args.markdown:
        print(markdown(loaded, table))
    else:
        print(text(loaded, table))
    return 0
