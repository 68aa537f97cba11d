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

"""Tests of ``gear-hil paper`` (gear_hil.cli.paper): the page it writes, end to end."""

import argparse
import re
import subprocess
import sys

from gear_hil.analysis import published as paper
from gear_hil.analysis.paper_figures import FIGURE_NAMES
from gear_hil.analysis.paper_page import check_targets, is_generated, MARKER
from gear_hil.analysis.study import SCENARIOS
from gear_hil.base.params import from_mapping
from gear_hil.cli.main import main
from gear_hil.cli.paper import command_line
from gear_hil.sim.simulate import SimConfig, simulate

# As the ``page`` fixture (conftest.py) runs the command.
ARGS = ['--seeds', '2', '--duration', '2', '--settle', '1', '--dt', '0.004', '--quiet']


def test_the_page_starts_with_the_marker_and_names_its_command(page):
    text = page['text']
    assert text.splitlines()[0] == MARKER and is_generated(page['out'])
    assert f'`gear-hil paper --seeds 2 --duration 2 --settle 1 --dt 0.004 --out {page["out"]} ' \
        f'--figures {page["figures"]}`' in text
    assert 'seeds 0–1' in text and 'dt 4 ms, duration 2 s' in text and 'settle 1 s' in text


def test_every_scenario_and_the_papers_numbers_are_on_the_page(page):
    text = page['text']
    for s in SCENARIOS:
        assert f'### {s.label}' in text
    for key, (p, a) in paper.GRADE_D_18.items():
        assert f'{p:g}' in text and f'{a:g}' in text, key
    for pct in paper.GRADE_D_18_REDUCTION_PCT.values():
        assert f'{pct:.2f} %' in text
    for grade, values in paper.SPEED_5.items():
        p, a = values['bounce_accel']
        assert re.search(rf'\| {grade} \| {p:g} \| {a:g} \|', text)
    for section in ('## Discussion', '## Actuator and controller constants',
                    '## Sensitivity (grade D, 18 m/s)', '### Reductions side by side'):
        assert section in text
    for item in ('§7 item 1', '§7 item 2', '§7 item 3', '§7 items 4 and 5', '§7 item 6'):
        assert item in text
    assert 'force_gain_n_s2_per_m6 | 5.8e+09 | N s^2/m^6' in text


def test_our_numbers_are_the_simulators(page):
    # The grade D passive bounce acceleration of the page is the mean over seeds 0 and 1.
    cfg = from_mapping(SimConfig, {'mode': 'passive', 'dt_s': 0.004, 'duration_s': 2.0,
                                   'settle_s': 1.0})
    per_seed = simulate(cfg, batch=2).rms(reduce=None)['bounce_accel']
    expected = f'| bounce acceleration (m/s^2) | {per_seed.mean():.4g} ± ' \
        f'{per_seed.std(ddof=1):.2g} |'
    section = page['text'].split('### grade D, 18 m/s')[1].split('###')[0]
    assert expected in section


def test_sensitivity_table_has_every_constant_and_factor(page):
    names = r'\| (valve force gain ka|spool travel limit|main-gear integral gain ki)[ (]'
    rows = [ln for ln in page['text'].splitlines() if re.match(names, ln)]
    assert len(rows) == 15
    for name in ('valve force gain ka', 'spool travel limit', 'main-gear integral gain ki'):
        assert [re.search(r'×([0-9.]+)', r).group(1) for r in rows if name in r] == \
            ['0.1', '0.3', '1', '3', '10']
    ka = [r for r in rows if 'valve force gain ka' in r]
    assert '| 2 |' in ka[0] and '| 200 |' in ka[-1]          # kN at full travel


def test_every_figure_exists_and_is_embedded(page):
    for name in FIGURE_NAMES:
        path = page['figures'] / name
        data = path.read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000, name
        assert f'](figures/{name})' in page['text']
    total = sum((page['figures'] / n).stat().st_size for n in FIGURE_NAMES)
    assert total < 4_000_000


def test_refusals_exit_2_in_one_line_and_touch_nothing(capsys, tmp_path):
    foreign = tmp_path / 'results.md'
    foreign.write_text('# hand-written results\n')
    for argv, needle in ((['--out', str(foreign)], 'pass --force'),
                         (['--seeds', '0'], '--seeds: must be >= 1'),
                         (['--out', str(tmp_path / 'r.md'), '--settle', '3'],
                          '--settle: must be below duration_s'),
                         (['--out', str(tmp_path / 'r.md'), '--dt', '0.005'],
                          'needs a sample rate above 200 Hz (dt below 5 ms), got 0.005 s; '
                          'or pass --no-laws')):
        code = main(['paper', *ARGS, '--figures', str(tmp_path / 'figs'), *argv])
        out, err = capsys.readouterr()
        assert code == 2 and out == '' and err.count('\n') == 1 and needle in err
    assert foreign.read_text() == '# hand-written results\n'
    assert not (tmp_path / 'figs').exists() and not (tmp_path / 'r.md').exists()


def test_command_line_lists_non_default_options():
    ns = argparse.Namespace(seeds=10, duration=30.0, settle=5.0, dt=0.001, params=None,
                            out='docs/results.md', figures='docs/figures')
    assert command_line(ns) == 'gear-hil paper --seeds 10'
    ns.dt, ns.params = 0.002, 'p.yaml'
    assert command_line(ns) == 'gear-hil paper --seeds 10 --dt 0.002 --params p.yaml'
    ns.no_laws = True
    assert command_line(ns).endswith(' --params p.yaml --no-laws')


def test_the_discussion_quotes_the_tables(page):
    # The ki x0.1 and nose sentences of the discussion restate the sensitivity and
    # scenario tables of the same page.
    text = page['text']
    row = next(ln for ln in text.splitlines()
               if ln.startswith('| main-gear integral gain ki | ×0.1 |'))
    ki_01 = float(row.split(' | ')[4].split(' ')[0])          # bounce accel. reduction, %
    verb = 'raises' if ki_01 < 0 else 'cuts'
    assert (f'With the main-gear ki ×0.1 the active gear {verb} bounce acceleration by '
            f'{abs(ki_01):.1f} %') in text
    nose = [float(re.search(r'\| strut travel, nose \(m\) \|[^|]+\|[^|]+\| (-?[0-9.]+)',
                            text.split(f'### {s.label}')[1]).group(1)) for s in SCENARIOS]
    assert 'For the nose gear (kp 0.1, ki 1 1/s) the active gear' in text
    lo, hi = min(nose), max(nose)
    if hi < 0:
        assert f'raises strut travel by {-hi:.1f} to {-lo:.1f} %' in text
    elif lo >= 0:
        assert f'cuts strut travel by {lo:.1f} to {hi:.1f} %' in text


def test_the_whole_command_loads_no_ros(tmp_path):
    # The figures come from the offline simulation itself, not from recordings written
    # with gear_hil.nodes.export, so a whole run never imports rclpy or a message package;
    # nor does running every law of the laws section (its modules load on first use).
    code = ('import sys; from gear_hil.cli.main import main; '
            f'code = main(["paper", "--seeds", "1", "--duration", "2", "--settle", "1", '
            f'"--dt", "0.004", "--quiet", "--no-laws", "--out", {str(tmp_path / "r.md")!r}, '
            f'"--figures", {str(tmp_path / "figs")!r}]); '
            'from gear_hil.analysis.law_study import LAWS, law_setup, run_mode; '
            'from gear_hil.base.params import from_mapping; '
            'from gear_hil.sim.simulate import SimConfig; '
            'cfg = from_mapping(SimConfig, {"mode": "active", "dt_s": 0.004, '
            '"duration_s": 0.2, "settle_s": 0.1}); '
            '[run_mode(cfg, 1, at_limit=True, law=law_setup(n), ride=True) for n in LAWS]; '
            'bad = sorted(m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "rosidl_runtime_py", "std_msgs", "sensor_msgs", "geometry_msgs")); '
            'print(bad); sys.exit(code or (1 if bad else 0))')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / 'figs' / 'psd_accel.png').is_file()


def test_the_page_lists_the_valves_at_their_limit(page):
    section = page['text'].split('### Valves at their limit')[1].split('##')[0]
    assert all(s.label in section for s in SCENARIOS) and ' %' in section


def test_the_laws_section_has_every_law_scenario_plant_and_valve(page):
    from gear_hil.analysis.law_study import (LAWS, ROBUST_LAWS, SIZING_FORCES_N,
                                             SIZING_SCENARIOS)

    text = page['text']
    section = text[text.index('## Beyond the paper: control laws that work'):
                   text.index('## Figures')]
    for s in SCENARIOS:
        part = section.split(f'#### {s.label}')[1]
        assert all(f'| `{law}` |' in part.split('####')[0] for law in LAWS), s.label
    robust = section.split('### Robustness')[1].split('### Valve sizing')[0]
    assert re.findall(r'#### `([a-z-]+)`', robust) == list(ROBUST_LAWS)
    sizing = section.split('### Valve sizing')[1]
    assert all(f'#### {s.label}' in sizing for s in SIZING_SCENARIOS)
    assert all(f'\n| {f / 1e3:g} |' in sizing for f in SIZING_FORCES_N)
    assert '**Which law to use.** `' in section
    assert "the paper's 54.9 %" in sizing and "the paper's 53.2 %" in sizing


def test_the_laws_numbers_are_the_simulators(page):
    # compensated-skyhook's grade D, 18 m/s bounce reduction on the page: the same law with
    # its defaults on seeds 0 and 1, against the passive runs.
    from gear_hil.analysis.law_study import law_setup

    cfg = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.004, 'duration_s': 2.0,
                                   'settle_s': 1.0})
    passive = simulate(cfg.replace(mode='passive'), batch=2).rms_of('bounce_accel_m_per_s2')
    active = simulate(cfg, batch=2, law=law_setup('compensated-skyhook')
                      ).rms_of('bounce_accel_m_per_s2')
    red = 100.0 * (1.0 - active / passive)
    section = page['text'].split('## Beyond the paper')[1].split('#### grade D, 18 m/s')[1]
    assert f'| `compensated-skyhook` | {red.mean():.1f} ± {red.std(ddof=1):.2g} % |' in section


def test_no_laws_writes_the_papers_page_alone(page, tmp_path):
    import shutil

    # Over a page with the laws section: its valve-sizing figure goes with it, so the next
    # run with the laws finds nothing of ours it may not replace (it refused before).
    out, figs = tmp_path / 'r.md', tmp_path / 'figures'  # where the page embeds them
    shutil.copytree(page['figures'], figs)
    out.write_text(page['text'], encoding='utf-8')
    assert (figs / 'valve_sizing.png').exists()
    argv = ['paper', '--seeds', '1', '--duration', '2', '--settle', '1', '--dt', '0.004',
            '--quiet', '--out', str(out), '--figures', str(figs)]
    assert main([*argv, '--no-laws']) == 0
    text = out.read_text(encoding='utf-8')
    assert '## Beyond the paper' not in text and '--no-laws`' in text
    assert not (figs / 'valve_sizing.png').exists()
    check_targets(out, figs, False)  # a run with the laws may replace everything again
