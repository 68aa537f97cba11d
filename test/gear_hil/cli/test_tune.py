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

"""``gear-hil tune``: JSON and table output, options reaching the config, bad input exit 2."""

import json
import re

import pytest

#: A quicker experiment (the search starts at kp = 10, trials of 0.4 s); same physics.
FAST = 'tuning:\n  kp_min: 10.0\n  duration_s: 0.4\n'


@pytest.fixture
def fast(tmp_path):
    f = tmp_path / 'fast.yaml'
    f.write_text(FAST)
    return str(f)


def test_json_holds_both_methods_the_zn_table_and_the_paper(cli, fast):
    code, out, err = cli('tune', '--gear', 'nose', '--json', '--quiet',
                         '--params', fast)
    assert code == 0 and err == ''
    doc = json.loads(out)
    assert list(doc['gears']) == ['nose']
    g = doc['gears']['nose']
    sim, lin = g['simulation'], g['linear']
    assert sim['method'] == 'simulation' and lin['method'] == 'linear'
    for r in (sim, lin):
        assert r['kcr'] > 1.0 and 0.0 < r['tcr_s'] < 0.01
        assert r['zn']['pid']['kp'] == pytest.approx(0.6 * r['kcr'])
        assert r['zn']['pid']['ki_per_s'] == pytest.approx(0.6 * r['kcr'] / (r['tcr_s'] / 2))
        assert r['zn']['pid']['kd_s'] == pytest.approx(0.6 * r['kcr'] * r['tcr_s'] / 8)
        assert r['zn']['p']['kp'] == pytest.approx(0.5 * r['kcr'])
        assert r['zn']['pi']['kp'] == pytest.approx(0.45 * r['kcr'])
    assert sim['kcr'] == pytest.approx(lin['kcr'], rel=0.15)
    assert lin['spool_amplitude_m'] == 0.001
    assert g['paper'] == {'kp': 0.1, 'ki_per_s': 1.0, 'kd_s': 0.0025,
                          'implied': pytest.approx({'kcr': 0.1 / 0.6, 'tcr_from_ki_s': 0.2,
                                                    'tcr_from_kd_s': 0.2})}
    assert doc['config']['dt_s'] == 0.001 and doc['config']['tuning']['kp_min'] == 10.0
    assert doc['units']['loop_stiffness_n_per_m'] == 'N/m'


def test_amplitude_and_dt_reach_the_config(cli, fast):
    code, out, _ = cli('tune', '--gear', 'left_main', '--json', '--quiet',
                       '--params', fast, '--amplitude', '0.5', '--dt', '0.0005')
    assert code == 0
    doc = json.loads(out)
    assert doc['config']['dt_s'] == 0.0005
    assert doc['config']['tuning']['spool_amplitude_fraction'] == 0.5
    assert doc['gears']['left_main']['linear']['spool_amplitude_m'] == pytest.approx(0.5e-3)


def test_table_shows_gains_side_by_side(cli, fast):
    code, out, _ = cli('tune', '--gear', 'left_main', '--params', fast, '--quiet')
    assert code == 0
    for text in ('left_main', 'simulation', 'linear (DF)', 'ZN P ', 'ZN PI ', 'ZN PID (sim)',
                 'ZN PID (linear)', 'paper PID', 'Tcr 0.006316 s (from ki)'):
        assert text in out
    assert 'nose' not in out.split('\n', 1)[1].split('kcr falls')[0]


@pytest.mark.parametrize('argv,needle', [
    (['--gear', 'tail'], "argument --gear: invalid choice: 'tail'"),
    (['--amplitude', '1.5'], '--amplitude: must be <= 1'),
    (['--dt', '0'], '--dt: must be >= 1e-06'),
    (['--params', '/nonexistent/p.yaml'], 'cannot read params file /nonexistent/p.yaml'),
])
def test_bad_input_exits_2_with_one_line(cli, argv, needle):
    code, out, err = cli('tune', '--quiet', *argv)
    assert code == 2 and out == ''
    assert err.startswith('gear-hil: error: ') and err.count('\n') == 1
    assert needle in err and 'Traceback' not in err


@pytest.mark.parametrize('text,needle', [
    ('runway:\n  grade: D\n', 'runway: unknown section'),
    ('tuning:\n  kp_min: 5.0\n  kp_max: 1.0\n', 'tuning.kp_max: must be above kp_min'),
    ('tuning:\n  bogus: 1\n', 'tuning.bogus: unknown parameter'),
    ('tuning:\n  kp_max: 1.0\n', 'no sustained oscillation for kp up to kp_max = 1'),
])
def test_bad_params_exit_2_with_one_line(cli, tmp_path, text, needle):
    f = tmp_path / 'p.yaml'
    f.write_text(text)
    code, out, err = cli('tune', '--gear', 'nose', '--quiet', '--params', str(f))
    assert code == 2 and out == ''
    assert err.startswith('gear-hil: error: ') and err.count('\n') == 1
    assert needle in err


LAW_ARGS = ['--seeds', '2', '--duration', '4', '--settle', '1', '--evaluations', '12', '--quiet']


def test_tuning_a_law_prints_a_params_file_better_than_its_start(cli, tmp_path):
    start = tmp_path / 'poor.yaml'
    start.write_text('all_gears:\n  damping_fraction: 0.1\n  skyhook_damping_n_s_per_m: 0.0\n'
                     '  valve:\n    spool_limit_m: 0.0012\n')
    code, out, err = cli('tune', '--controller', 'compensated-skyhook', '--controller-params',
                         start, *LAW_ARGS)
    assert code == 0 and err == ''
    head = [line for line in out.splitlines() if line.startswith('#')]
    assert 'objective bounce' in head[0] and 'grade D at 18 m/s, 2 seeds' in head[0]
    assert 'the best is stable with the valve as modelled and +/-20 %' in head[1]
    best = tmp_path / 'best.yaml'
    best.write_text(out)  # the whole output is a --controller-params file
    code, sim, _ = cli('simulate', '--mode', 'active', '--controller', 'compensated-skyhook',
                       '--controller-params', best, '--duration', '4', '--settle', '1',
                       '--json', '--quiet')
    assert code == 0
    law = json.loads(sim)['config']['law_params']['left_main']
    assert 0.3 < law['damping_fraction'] <= 0.95
    assert law['valve']['spool_limit_m'] == 0.0012  # the user's other parameters kept


def test_the_centralised_lqr_is_tuned_too_and_its_file_is_one_set(cli, tmp_path):
    # A heavy force cost (force scale 0.5 of the valve's maximum) and a tight travel scale
    # leave the LQR with little to do: the search finds more, on the same runways.
    start = tmp_path / 'poor.yaml'
    start.write_text('force_scale_fraction: 0.5\ntravel_scale_m: 0.01\ngain_margin: 1.5\n')
    code, out, err = cli('tune', '--controller', 'lqr', '--controller-params', start,
                         *LAW_ARGS)
    assert code == 0 and err == ''
    ratios = re.search(r'^# start ([0-9.]+) .*, best ([0-9.]+) ', out, re.M)
    assert float(ratios.group(2)) < float(ratios.group(1)) - 0.1
    tuned = dict(re.findall(r'([a-z0-9_]+) ([0-9.e+-]+)',
                            re.search(r'^# tuned: (.*) \(its one set\)', out, re.M).group(1)))
    assert set(tuned) == {'pitch_accel_scale_rad_per_s2', 'roll_accel_scale_rad_per_s2',
                          'travel_scale_m', 'force_scale_fraction'}
    best = tmp_path / 'best.yaml'
    best.write_text(out)
    code, sim, _ = cli('simulate', '--mode', 'active', '--controller', 'lqr',
                       '--controller-params', best, '--duration', '4', '--settle', '1',
                       '--json', '--quiet')
    assert code == 0
    law = json.loads(sim)['config']['law_params']
    assert 'left_main' not in law and law['gain_margin'] == 1.5  # one set, the rest kept
    assert law['force_scale_fraction'] == float(tuned['force_scale_fraction'])


def test_tuning_json_says_whether_anything_was_stable(cli, tmp_path):
    # A law modelling the valve at a tenth of its strength cancels 10 x its rho: with
    # 3 evaluations nothing stable is found, and the exit code says so.
    bad = tmp_path / 'bad.yaml'
    bad.write_text('all_gears:\n  damping_fraction: 0.9\n  valve:\n    gain_n_per_m2: 2.0e+9\n')
    argv = ['tune', '--controller', 'compensated-skyhook', '--controller-params', bad,
            '--seeds', '1', '--duration', '2', '--settle', '1', '--evaluations', '3', '--quiet']
    code, out, err = cli(*argv, '--json')
    doc = json.loads(out)
    assert code == 1 and doc['stable'] is False and doc['best_ratio'] is None
    assert doc['law_params'] is None and doc['grade'] == 'D' and doc['valve_gain_margin'] == 0.2
    assert err.startswith('gear-hil tune: no candidate was stable') and err.count('\n') == 1
    code, out, _ = cli(*argv)
    assert code == 1 and all(line.startswith('#') for line in out.splitlines())


@pytest.mark.parametrize('argv, needle', [
    (['--controller', 'pid'], 'the PID is tuned by Ziegler-Nichols'),
    (['--objective', 'wk'], '--objective needs --controller'),
    (['--controller', 'skyhook', '--gear', 'nose'], '--gear and --amplitude belong'),
    (['--controller', 'skyhook', '--seeds', '0'], '--seeds: must be >= 1'),
    (['--controller', 'skyhook', '--valve-gain-margin', '1.5'], '--valve-gain-margin'),
    (['--controller', 'gear_control.law:StrutSample'], 'has no reset or update()'),
    (['--controller', 'gear_control.pid:PidLaw'], 'the PID is tuned by Ziegler-Nichols'),
])
def test_bad_law_tuning_input_is_one_line_and_exit_2(one_line_error, argv, needle):
    one_line_error(['tune', *argv], needle)
