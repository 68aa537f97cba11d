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

"""Tests of ``gear-hil report`` (gear_hil.cli.report): the command's table, figures, bad input."""

import re

from gear_hil.analysis.figures import TIME_FIGURES
from gear_hil.analysis.report import default_out_dir, MARKDOWN_NAME
from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.analysis.signals import PSD_SEGMENT_S, rms_table
from gear_hil.bag.writer import McapWriter
from gear_hil.cli.main import main
import pytest

SETTLE = '1'
#: The report's figures: the runway (the stem write_runway_figure defaults to), the time
#: histories of gear_hil.analysis.figures, the PSDs (write_psd_figure's default stem).
FIGURES = ['fig03_runway_profile', *(f[0] for f in TIME_FIGURES), 'psd_accel']


@pytest.fixture(scope='module')
def runs(runs):
    """Return the passive and active recordings (test/gear_hil/conftest.py), reported once.

    As there, with ``'out'``: the report's default folder, next to the active file.
    """
    code = main(['report', '--passive', str(runs['passive']), '--active', str(runs['active']),
                 '--settle', SETTLE, '--quiet'])
    assert code == 0
    return {**runs, 'out': default_out_dir(runs['active'])}


def test_default_folder_is_next_to_the_active_file(runs):
    assert runs['out'] == runs['dir'] / 'active-report'
    assert (runs['out'] / MARKDOWN_NAME).is_file()


def test_table_values_are_rms_table_of_each_file(runs):
    text = (runs['out'] / MARKDOWN_NAME).read_text(encoding='utf-8')
    pas, act = rms_table(runs['passive'], 1.0), rms_table(runs['active'], 1.0)
    rows = dict(re.findall(r'^\| ([a-z ,]+) \([^)]*\) \| (.+) \|$', text, re.M))
    for key, label, _ in ROWS:
        p, a = _get(pas, key), _get(act, key)
        assert rows[label].split(' | ') == [f'{p:.4g}', f'{a:.4g}',
                                            f'{100.0 * (1.0 - a / p):.1f} %']
    assert pas['bounce_accel'] != act['bounce_accel']  # the active gear does something


def test_the_page_has_each_runs_controller_state(runs):
    from gear_hil.analysis.signals import analyze, load

    text = (runs['out'] / MARKDOWN_NAME).read_text(encoding='utf-8')
    assert '## Controller state' in text
    rows = re.findall(r'^\| (passive|active) \| (nose|left_main|right_main) \| (.+) \|$', text,
                      re.M)
    assert [(r[0], r[1]) for r in rows] == [(run, g) for run in ('passive', 'active')
                                            for g in ('nose', 'left_main', 'right_main')]
    active = analyze(load(runs['active']), 1.0).controller
    for run, gear, cells in rows:
        saturated, safe, terms = cells.split(' | ')
        if run == 'passive':  # the passive gear: the safety layer's neutral valve each step
            assert safe == '100.0 %' and 'error_m nan m' in terms
        else:
            assert safe == '0.0 %'
            assert saturated == f"{100 * active[gear]['saturated_share']:.1f} %"
            assert f"error_m {active[gear]['rms.error_m']:.4g} m" in terms


def test_every_figure_is_a_valid_png_referenced_by_the_page(runs, png_size):
    text = (runs['out'] / MARKDOWN_NAME).read_text(encoding='utf-8')
    files = sorted(p.stem for p in runs['out'].glob('*.png'))
    assert files == sorted(FIGURES)
    for stem in FIGURES:
        (width, height), size = png_size(runs['out'] / f'{stem}.png')
        assert width >= 600 and height >= 300 and 20_000 < size < 400_000
        assert f']({stem}.png)' in text
    for n in range(3, 11):
        assert f'*Figure {n}.*' in text
    assert f'{PSD_SEGMENT_S:g} s segments, 50 % overlap' in text  # the PSD settings used


def test_swapped_files_warn_in_one_line(runs, capsys):
    out = runs['dir'] / 'swapped'
    code = main(['report', '--passive', str(runs['active']), '--active', str(runs['passive']),
                 '--out', str(out), '--settle', SETTLE, '--quiet', '--window', '1'])
    stdout, err = capsys.readouterr()
    assert code == 0 and 'bounce acceleration' in stdout
    warnings = [ln for ln in err.splitlines() if 'warning' in ln]
    assert len(warnings) == 1 and 'the --passive recording is a active run' in warnings[0]
    assert 'not comparable' in (out / MARKDOWN_NAME).read_text(encoding='utf-8')


def test_bad_input_exits_2_with_one_line(runs, one_line_error, tmp_path):
    p, a = str(runs['passive']), str(runs['active'])
    one_line_error(['report', '--passive', str(tmp_path / 'no.mcap'), '--active', a],
                   '--passive: ')
    one_line_error(['report', '--passive', p, '--active', str(tmp_path)],
                   '--active: ')
    one_line_error(['report', '--passive', p, '--active', a], 'is not empty')
    junk = tmp_path / 'junk.mcap'
    junk.write_text('not a recording')
    one_line_error(['report', '--passive', str(junk), '--active', a,
                   '--out', str(tmp_path / 'r1')], 'not an MCAP file')
    empty = tmp_path / 'empty.mcap'
    with McapWriter(empty):
        pass
    one_line_error(['report', '--passive', p, '--active', str(empty),
                   '--out', str(tmp_path / 'r2')], 'no messages on')
    one_line_error(['report', '--passive', p, '--active', a, '--out',
                   str(tmp_path / 'r3'), '--settle', '9'], 'leaves fewer than two')
    one_line_error(['report', '--passive', p, '--active', a, '--out',
                   str(tmp_path / 'r4'), '--window', '0'], '--window: must be > 0')
    one_line_error(['report', '--active', a], '--passive')
    assert not any((tmp_path / f'r{i}').exists() for i in range(1, 5))  # nothing half-written


def test_a_law_other_than_the_pid_is_named_in_the_report(cli, tmp_path):
    args = ['--duration', '2', '--settle', '1', '--seed', '1', '--quiet']
    passive, law = tmp_path / 'passive.mcap', tmp_path / 'law.mcap'
    assert cli('simulate', *args, '--mode', 'passive', '--out', passive)[0] == 0
    assert cli('simulate', *args, '--mode', 'active', '--controller', 'skyhook',
               '--out', law)[0] == 0
    code, _, _ = cli('report', '--passive', passive, '--active', law, '--out', tmp_path / 'r',
                     '--quiet')
    assert code == 0
    text = (tmp_path / 'r' / MARKDOWN_NAME).read_text()
    assert '- active: `' in text and 'mode active (law skyhook), runway grade D' in text
    assert 'mode passive, runway grade D' in text


def test_one_report_compares_passive_the_pid_and_a_law(cli, tmp_path, png_size):
    args = ['--duration', '2', '--settle', '1', '--seed', '1', '--quiet']
    files = {name: tmp_path / f'{name}.mcap' for name in ('passive', 'pid', 'law')}
    assert cli('simulate', *args, '--mode', 'passive', '--out', files['passive'])[0] == 0
    assert cli('simulate', *args, '--mode', 'active', '--out', files['pid'])[0] == 0
    assert cli('simulate', *args, '--mode', 'active', '--controller', 'compensated-skyhook',
               '--out', files['law'])[0] == 0
    code, out, _ = cli('report', '--passive', files['passive'], '--active', files['pid'],
                       files['law'], '--quiet')
    assert code == 0
    folder = tmp_path / 'pid-comparison'  # next to the first active file
    text = (folder / MARKDOWN_NAME).read_text()
    assert text.startswith('# Passive vs pid, compensated-skyhook: ')
    assert '- pid: `' in text and '- compensated-skyhook: `' in text
    assert ('| response | passive RMS | pid RMS | pid reduction | compensated-skyhook RMS | '
            'compensated-skyhook reduction |') in text
    # Each column is that file's RMS table, as a pair report of it would give.
    tables = {n: rms_table(f, 1.0) for n, f in files.items()}
    rows = dict(re.findall(r'^\| ([a-z ,]+) \([^)]*\) \| (.+) \|$', text, re.M))
    for key, label, _ in ROWS:
        p = _get(tables['passive'], key)
        want = [f'{p:.4g}']
        for name in ('pid', 'law'):
            a = _get(tables[name], key)
            want += [f'{a:.4g}', f'{100.0 * (1.0 - a / p):.1f} %']
        assert rows[label].split(' | ') == want, label
    assert 'reduction of each: pid, compensated-skyhook' in out
    assert sorted(p.stem for p in folder.glob('*.png')) == sorted(FIGURES)
    for png in folder.glob('*.png'):
        assert png_size(png)[0][0] >= 200
    assert 'passive and pid, compensated-skyhook' in text  # every figure overlays both


def test_a_comparison_refuses_a_file_given_twice_and_labels_two_runs_of_one_law(
        cli, tmp_path, one_line_error):
    args = ['--duration', '2', '--settle', '1', '--quiet', '--mode', 'active']
    passive, a, b = (tmp_path / f'{n}.mcap' for n in ('passive', 'a', 'b'))
    assert cli('simulate', *args[:-2], '--seed', '1', '--mode', 'passive', '--out',
               passive)[0] == 0
    assert cli('simulate', *args, '--seed', '1', '--out', a)[0] == 0
    assert cli('simulate', *args, '--seed', '1', '--out', b)[0] == 0
    one_line_error(['report', '--passive', passive, '--active', a, a, '--out',
                    tmp_path / 'r'], '--active: a recording given twice')
    code, out, _ = cli('report', '--passive', passive, '--active', a, b, '--out',
                       tmp_path / 'r', '--quiet')
    assert code == 0 and 'pid (a), pid (b)' in out
