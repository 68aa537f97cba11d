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

"""Tests of ``gear-hil simulate`` (gear_hil.cli.simulate): JSON output, table, runway sources."""

import json

import numpy as np
import pytest


def test_simulate_json_has_the_documented_keys(cli):
    code, out, err = cli('simulate', '--duration', '3', '--settle', '1', '--json',
                         '--mode', 'passive', '--seed', '4')
    assert code == 0 and err == ''
    doc = json.loads(out)
    rms = doc['rms']
    for key in ('bounce_accel', 'pitch_accel', 'roll_accel', 'bounce_disp', 'pitch_disp',
                'roll_disp'):
        assert rms[key] > 0.0
    assert set(rms['strut_travel']) == {'nose', 'left_main', 'right_main'}
    cfg = doc['config']
    assert cfg['mode'] == 'passive' and cfg['runway']['seed'] == 4
    assert cfg['runway']['grade'] == 'D' and cfg['runway']['speed_m_per_s'] == 18.0
    assert cfg['settle_s'] == 1.0 and cfg['n_steps'] == 3000
    assert cfg['plant']['airframe']['fuselage_mass_kg'] == 22000.0
    assert doc['units']['bounce_accel'] == 'm/s^2'


def test_simulate_options_reach_the_config(cli, tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('airframe:\n  fuselage_mass_kg: 25000.0\nactuator:\n  spool_limit_m: 0.002\n'
                 'controller:\n  nose:\n    gains:\n      kp: 0.2\n')
    code, out, _ = cli('simulate', '--duration', '2', '--settle', '0.5', '--json',
                       '--grade', 'custom', '--sigma', '0.01', '--alpha', '0.2',
                       '--speed', '5', '--dt', '0.002', '--tracks', 'delayed',
                       '--coherence', '0.5', '--params', str(f), '--quiet')
    assert code == 0
    cfg = json.loads(out)['config']
    assert cfg['runway'] == {'grade': 'custom', 'sigma_m': 0.01, 'alpha_rad_per_m': 0.2,
                             'speed_m_per_s': 5.0, 'tracks': 'delayed', 'coherence': 0.5,
                             'seed': 0}
    assert cfg['dt_s'] == 0.002 and cfg['n_steps'] == 1000
    assert cfg['plant']['airframe']['fuselage_mass_kg'] == 25000.0
    assert cfg['plant']['actuator']['spool_limit_m'] == 0.002
    assert cfg['controller']['nose']['gains']['kp'] == 0.2


def test_simulate_table(cli):
    code, out, _ = cli('simulate', '--duration', '2', '--settle', '1')
    assert code == 0 and 'bounce acceleration' in out and 'strut travel, left main' in out


def test_runway_section_of_params_is_used_and_flags_win(cli, tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('runway:\n  seed: 7\n  tracks: delayed\n  grade: custom\n  sigma_m: 0.01\n')
    code, out, _ = cli('simulate', '--duration', '2', '--settle', '1', '--json',
                       '--params', str(f))
    assert code == 0
    rw = json.loads(out)['config']['runway']
    assert (rw['seed'], rw['tracks'], rw['grade'], rw['sigma_m']) == (7, 'delayed', 'custom', 0.01)
    code, out, _ = cli('simulate', '--duration', '2', '--settle', '1', '--json',
                       '--params', str(f), '--seed', '3')
    assert json.loads(out)['config']['runway']['seed'] == 3


def test_diverging_active_run_and_odd_files_exit_2(cli, tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('airframe:\n  nose:\n    strut_stiffness_n_per_m: 1.0e+300\n')
    code, _, err = cli('simulate', '--duration', '2', '--settle', '1', '--params', str(f))
    assert code == 2 and err.count('\n') == 1 and 'diverged' in err
    g = tmp_path / 'latin1.yaml'
    g.write_bytes(b'airframe:\n  # \xe9\n')
    code, _, err = cli('simulate', '--params', str(g))
    assert code == 2 and 'not UTF-8' in err
    h = tmp_path / 'delay.yaml'
    h.write_text('actuator:\n  transport_delay_s: 1.0e+12\n')
    code, _, err = cli('simulate', '--params', str(h))
    assert code == 2 and 'actuator.transport_delay_s: must be <= 1' in err


def test_simulate_a_bump_and_a_measured_profile(cli, tmp_path):
    # A 5 cm bump 20 m ahead at 10 m/s: flat until the nose reaches it, then a response.
    code, out, _ = cli('simulate', '--bump', '0.05,2,20', '--speed', '10',
                       '--duration', '6', '--settle', '0', '--json', '--mode', 'passive')
    assert code == 0
    doc = json.loads(out)
    assert doc['config']['runway_source'] == {'bump': {'height_m': 0.05, 'length_m': 2.0,
                                                       'start_m': 20.0}}
    assert doc['rms']['bounce_accel'] > 0.0
    f = tmp_path / 'runway.csv'
    f.write_text('distance_m,elevation_m\n0,0\n30,0.01\n200,0\n')
    code, out, _ = cli('simulate', '--profile', str(f), '--speed', '5',
                       '--duration', '4', '--settle', '1', '--json')
    assert code == 0 and json.loads(out)['config']['runway_source'] == {'profile_csv': str(f)}
    g = tmp_path / 'short.csv'
    g.write_text('distance_m,elevation_m\n0,0\n3,0.01\n')
    code, _, err = cli('simulate', '--profile', str(g), '--duration', '4',
                       '--settle', '1')
    assert code == 2 and err.count('\n') == 1
    code, _, err = cli('simulate', '--bump', '0.05,2')
    assert code == 2 and '--bump: expected H,L,X0' in err


def test_bump_response_starts_when_the_nose_meets_the_bump():
    from gear_hil.base.params import from_mapping
    from gear_hil.sim.simulate import SimConfig, simulate
    from runway_gen import bump_profile, ProfileRunway

    cfg = from_mapping(SimConfig, {'mode': 'passive', 'duration_s': 4.0, 'settle_s': 0.0,
                                   'runway': {'speed_m_per_s': 10.0}})
    runway = ProfileRunway(bump_profile(0.05, 2.0, 20.0, end_m=100.0), 10.0, cfg.dt_s,
                           cfg.plant.airframe.wheelbase_m)
    sig = simulate(cfg, keep=True, runway=runway).signals
    t = np.arange(cfg.n_steps) * cfg.dt_s
    moving = np.abs(sig['nose_strut_m']) > 1e-9
    assert t[moving][0] == pytest.approx(2.0, abs=2e-3)   # the nose reaches x = 20 m at 2 s
    assert np.all(sig['bounce_m'][t < 1.99] == 0.0)


ARGS = ['--duration', '4', '--settle', '1', '--seed', '2', '--json', '--quiet']


def test_a_named_law_runs_and_is_named_in_the_json(cli, tmp_path):
    code, out, _ = cli('simulate', *ARGS, '--mode', 'passive')
    passive = json.loads(out)
    code, out, err = cli('simulate', *ARGS, '--mode', 'active',
                         '--controller', 'compensated-skyhook')
    assert code == 0 and err == ''
    doc = json.loads(out)
    assert doc['config']['law'] == 'compensated-skyhook'
    assert doc['config']['law_params']['nose']['strut_damping_n_s_per_m'] == 1.43e5
    assert doc['config']['law_params']['left_main']['damping_fraction'] == 0.8
    assert set(doc['rms']) == set(passive['rms'])
    assert doc['rms']['bounce_accel'] < 0.9 * passive['rms']['bounce_accel']


def test_controller_pid_is_the_default_active_run(cli, tmp_path):
    _, default, _ = cli('simulate', *ARGS, '--mode', 'active')
    _, pid, _ = cli('simulate', *ARGS, '--mode', 'active', '--controller', 'pid')
    assert pid == default  # same keys, same numbers: the PID's parameters are `controller`
    f = tmp_path / 'pid.yaml'
    f.write_text('all_gears:\n  gains:\n    kp: 0.5\nnose:\n  gains:\n    ki_per_s: 2.0\n')
    _, out, _ = cli('simulate', *ARGS, '--mode', 'active', '--controller', 'pid',
                    '--controller-params', f)
    ctl = json.loads(out)['config']['controller']
    assert ctl['nose']['gains']['kp'] == 0.5 and ctl['nose']['gains']['ki_per_s'] == 2.0
    main = ctl['left_main']['gains']
    assert main['kp'] == 0.5 and main['ki_per_s'] == 190.0


def test_controller_params_reach_the_law_all_gears_first(cli, tmp_path):
    f = tmp_path / 'law.yaml'
    f.write_text('all_gears:\n  skyhook_damping_n_s_per_m: 1000.0\n'
                 'nose:\n  damping_fraction: 0.5\n')
    code, out, _ = cli('simulate', *ARGS, '--mode', 'active', '--controller',
                       'compensated-skyhook', '--controller-params', f)
    law = json.loads(out)['config']['law_params']
    assert code == 0
    assert [law[g]['skyhook_damping_n_s_per_m'] for g in law] == [1000.0] * 3
    assert law['nose']['damping_fraction'] == 0.5
    assert law['left_main']['damping_fraction'] == 0.8


@pytest.mark.parametrize('extra, needle', [
    (['--controller', 'no-such-law'], "unknown controller 'no-such-law' (known: pid, skyhook"),
    (['--controller', 'gear_hil_no_such_module:Law'], 'cannot import gear_hil_no_such_module'),
    (['--controller', 'gear_control.law:MEASUREMENTS'], 'is not a class'),
    (['--controller', 'gear_control.law:StrutSample'], 'has no reset or update() method'),
    (['--controller-params', 'x.yaml'], '--controller-params needs --controller'),
    (['--controller', 'skyhook', '--mode', 'passive'], '--controller needs --mode active'),
])
def test_a_bad_controller_is_one_line_and_exit_2(one_line_error, extra, needle):
    argv = ['simulate', '--duration', '2', '--settle', '1', '--quiet', '--mode', 'active']
    one_line_error(argv + extra, needle)


@pytest.mark.parametrize('text, needle', [
    ('nose:\n  damping_fraction: 1.5\n', 'nose.damping_fraction: must be <= 1'),
    ('nose:\n  damping: 0.5\n', 'nose.damping'),
    ('tail:\n  damping_fraction: 0.5\n', 'unknown section'),
    ('all_gears: 3\n', 'all_gears: expected a mapping'),
])
def test_bad_controller_params_are_one_line_and_exit_2(one_line_error, tmp_path, text,
                                                       needle):
    f = tmp_path / 'law.yaml'
    f.write_text(text)
    one_line_error(['simulate', '--duration', '2', '--settle', '1', '--quiet', '--mode',
                    'active', '--controller', 'compensated-skyhook', '--controller-params',
                    str(f)], needle)


def test_the_json_reports_the_linearised_loop_of_the_law(cli):
    _, out, _ = cli('simulate', *ARGS, '--mode', 'active', '--controller', 'compensated-skyhook')
    loop = json.loads(out)['stability']
    assert loop['checked'] and loop['stable'] and loop['law'] == 'compensated-skyhook'
    assert 0.0 < loop['margin'] < 1.0 and loop['unstable_gain_fractions'] is None
    _, out, _ = cli('simulate', *ARGS, '--mode', 'active')
    loop = json.loads(out)['stability']
    # The paper's PID: unstable linearisations near neutral (docs/model.md, "Proof (f)").
    assert loop['law'] == 'pid' and not loop['stable'] and loop['margin'] < 0.0
    lo, hi = loop['unstable_gain_fractions']
    assert 0.0 < lo < hi < 0.2
    _, out, _ = cli('simulate', *ARGS, '--mode', 'passive')
    assert json.loads(out)['stability']['checked'] is False


def test_the_table_says_whether_the_loop_is_stable(cli):
    code, out, _ = cli('simulate', '--duration', '3', '--settle', '1', '--quiet', '--mode',
                       'active', '--controller', 'skyhook')
    assert code == 0
    assert out.splitlines()[-1].startswith('linearised loop (skyhook): stable, spectral radius')
    _, out, _ = cli('simulate', '--duration', '3', '--settle', '1', '--quiet', '--mode',
                    'active')
    assert 'linearised loop (pid): UNSTABLE for loop gains' in out.splitlines()[-1]


def test_out_dir_writes_a_rosbag2_bag_folder_the_verbs_read(cli, one_line_error, tmp_path):
    from gear_hil.analysis.runs import read_recording
    from gear_hil.nodes.replay import load_schedule
    from rosbags.rosbag2 import Reader

    bag = tmp_path / 'run1'
    code, _, err = cli('simulate', '--duration', '0.2', '--settle', '0.1', '--quiet', '--out',
                       f'{bag}/')
    assert code == 0 and f'wrote {bag}' in err
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'run1_0.mcap']
    with Reader(bag) as reader:  # rosbags, unmodified, on the folder
        assert reader.ros_distro == 'jazzy'
        assert reader.message_count == 200 * 13  # 10 step topics, 3 controller states
        assert sum(1 for _ in reader.messages()) == reader.message_count
    code, out, _ = cli('analyze', bag, '--json', '--quiet')
    assert code == 0 and json.loads(out)['analysis']['finished'] is True
    assert read_recording(bag).path == bag  # gear-hil report's reading (its figures cost more)
    code, _, err = cli('report', '--passive', tmp_path / 'none', '--active', bag)
    assert code == 2 and '--passive: ' in err  # the folder passes, the missing file not
    schedule, rec = load_schedule(str(bag), None, 1.0)  # gear-hil replay's reading
    assert sum(rec.counts.values()) == 200 * 13
    one_line_error(['simulate', '--duration', '0.2', '--settle', '0', '--out', bag], 'exists')
    one_line_error(['simulate', '--duration', '0.2', '--settle', '0', '--out', f'{tmp_path}/'],
                   'a bag folder is created new')
    one_line_error(['simulate', '--duration', '0.2', '--settle', '0', '--out',
                    f'{tmp_path}/x.mcap/'], 'ends in a slash')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['run1']
