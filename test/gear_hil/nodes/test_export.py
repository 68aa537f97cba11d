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

"""Tests of gear_hil.nodes.export.write_offline_mcap.

An offline run recorded as the DDS stack would.
"""

import json
from pathlib import Path

from gear_hil import __version__
from gear_hil.bag.reader import read_run
from gear_hil.base.errors import RecordingExistsError
from gear_hil.base.params import from_mapping
from gear_hil.contract import topics
from gear_hil.nodes.export import write_offline_mcap
from gear_hil.sim.simulate import SimConfig, simulate
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

GEARS = ('nose', 'left_main', 'right_main')
DOF = ['bounce', 'pitch', 'roll', 'nose_unsprung', 'left_main_unsprung',
       'right_main_unsprung']
POSITIONS = ['bounce_m', 'pitch_rad', 'roll_rad', 'nose_unsprung_m', 'left_main_unsprung_m',
             'right_main_unsprung_m']
VELOCITIES = ['bounce_velocity_m_per_s', 'pitch_velocity_rad_per_s', 'roll_velocity_rad_per_s',
              'nose_unsprung_velocity_m_per_s', 'left_main_unsprung_velocity_m_per_s',
              'right_main_unsprung_velocity_m_per_s']


def _config(**kw):
    base = {'mode': 'active', 'duration_s': 0.6, 'settle_s': 0.2,
            'runway': {'grade': 'D', 'speed_m_per_s': 18.0, 'seed': 3}}
    return from_mapping(SimConfig, {**base, **kw})


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Return a short active run, kept and written once for the whole module."""
    cfg = _config()
    res = simulate(cfg, keep=True)
    path = tmp_path_factory.mktemp('export') / 'run.mcap'
    counts = write_offline_mcap(path, cfg, res)
    return {'cfg': cfg, 'res': res, 'sig': res.signals, 'path': path, 'counts': counts,
            'rec': read_run(path)}


def _stamp(m):
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def test_the_run_is_non_trivial(run):
    sig, res = run['sig'], run['res']
    assert run['cfg'].n_steps == 600
    assert np.abs(sig['bounce_accel_m_per_s2']).max() > 0.1
    assert np.abs(res.valve_command_m).max() > 1e-5
    assert np.abs(sig['left_main_active_force_n']).max() > 100.0


def test_returned_counts(run):
    n = run['cfg'].n_steps
    assert run['counts'] == {**{t: n for t in topics.step_topics(state=True)},
                             topics.DIAGNOSTICS: 0}
    assert run['rec'].counts == run['counts']


def test_file_is_a_finished_ros2_recording_of_every_contract_topic(run):
    rec = run['rec']
    assert rec.finished
    assert rec.profile == 'ros2'
    assert list(rec.topics) == list(topics.recorded_topics(state=True))
    for topic in topics.recorded_topics(state=True):
        type_name = topics.TOPICS[topic]
        assert rec[topic].type_name == type_name
        assert rec[topic].message_encoding == 'cdr'


def test_every_step_topic_has_one_message_per_step_stamped_k_dt(run):
    n = run['cfg'].n_steps
    expected = np.arange(n, dtype=np.int64) * 1_000_000  # dt = 1 ms
    for topic in topics.step_topics(state=True):
        rec = run['rec'][topic]
        assert len(rec) == n, topic
        assert np.array_equal(rec.log_time_ns, expected), topic
        assert np.array_equal(rec.publish_time_ns, expected), topic
        msgs = rec.decode()
        if topic == topics.CLOCK:
            stamps = [m.clock.sec * 1_000_000_000 + m.clock.nanosec for m in msgs]
        else:
            stamps = [_stamp(m) for m in msgs]
        assert np.array_equal(stamps, expected), topic


def test_metadata(run):
    meta = run['rec'].metadata
    gh = meta['gear_hil']
    assert json.loads(gh['config']) == run['cfg'].to_dict()
    assert gh['version'] == __version__
    assert gh['interface_version'] == '1.2'
    assert gh['timing'] == 'offline'
    counts = meta['gear_hil.counts']
    assert counts['expected_steps'] == '600'
    assert {t: int(counts[t]) for t in topics.recorded_topics(state=True)} == run['counts']


def test_runway_messages(run, assert_close):
    msgs, sig = run['rec'].decode(topics.RUNWAY), run['sig']
    assert all(list(m.name) == list(GEARS) for m in msgs)
    for i, g in enumerate(GEARS):
        assert_close([m.position[i] for m in msgs], sig[f'{g}_elevation_m'])
        assert_close([m.velocity[i] for m in msgs], sig[f'{g}_elevation_rate_m_per_s'])
    assert all(len(m.effort) == 0 for m in msgs)


@pytest.mark.parametrize('gear', GEARS)
def test_strut_messages_carry_s_s_dot_and_the_force_held_until_t_k(run, gear, assert_close):
    msgs, sig = run['rec'].decode(topics.strut_topic(gear)), run['sig']
    assert all(list(m.name) == [gear] for m in msgs)
    assert_close([m.position[0] for m in msgs], sig[f'{gear}_strut_m'])
    assert_close([m.velocity[0] for m in msgs], sig[f'{gear}_strut_rate_m_per_s'])
    effort = np.array([m.effort[0] for m in msgs])
    force = sig[f'{gear}_active_force_n']
    assert effort[0] == 0.0
    assert_close(effort[1:], force[:-1])


@pytest.mark.parametrize('i, gear', list(enumerate(GEARS)))
def test_valve_messages_are_the_simulator_commands(run, i, gear, assert_close):
    msgs = run['rec'].decode(topics.valve_topic(gear))
    assert all(list(m.name) == [gear] for m in msgs)
    assert all(len(m.velocity) == len(m.effort) == 0 for m in msgs)
    assert_close([m.position[0] for m in msgs], run['res'].valve_command_m[:, i])


def test_airframe_state_messages(run, assert_close):
    msgs, sig = run['rec'].decode(topics.AIRFRAME_STATE), run['sig']
    assert all(list(m.name) == DOF for m in msgs)
    for j in range(6):
        assert_close([m.position[j] for m in msgs], sig[POSITIONS[j]])
        assert_close([m.velocity[j] for m in msgs], sig[VELOCITIES[j]])


def test_airframe_accel_messages(run, assert_close):
    msgs, sig = run['rec'].decode(topics.AIRFRAME_ACCEL), run['sig']
    assert all(m.header.frame_id == 'fuselage_cg' for m in msgs)
    assert_close([m.accel.linear.z for m in msgs], sig['bounce_accel_m_per_s2'])
    assert_close([m.accel.angular.y for m in msgs], sig['pitch_accel_rad_per_s2'])
    assert_close([m.accel.angular.x for m in msgs], sig['roll_accel_rad_per_s2'])


def test_rosbags_reads_the_file_with_the_same_values(run, assert_close):
    sig = run['sig']
    with AnyReader([Path(run['path'])]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in conns.items()} == {
            t: topics.TOPICS[t] for t in topics.recorded_topics(state=True)}
        assert {t: c.msgcount for t, c in conns.items()} == run['counts']
        for topic, conn in conns.items():
            (qos,) = conn.ext.offered_qos_profiles
            assert qos.reliability.name == 'RELIABLE'
            if topic == topics.DIAGNOSTICS:
                assert (qos.durability.name, qos.depth) == ('VOLATILE', 100)
            else:
                assert (qos.durability.name, qos.depth) == ('VOLATILE', 1000)
        strut = conns[topics.strut_topic('left_main')]
        stamps, pos, vel, eff = [], [], [], []
        for _, t_ns, raw in reader.messages(connections=[strut]):
            m = reader.deserialize(raw, strut.msgtype)
            assert t_ns == _stamp(m)
            stamps.append(t_ns)
            pos.append(m.position[0])
            vel.append(m.velocity[0])
            eff.append(m.effort[0])
    assert stamps == [k * 1_000_000 for k in range(run['cfg'].n_steps)]
    assert_close(pos, sig['left_main_strut_m'])
    assert_close(vel, sig['left_main_strut_rate_m_per_s'])
    assert_close(eff, np.r_[0.0, sig['left_main_active_force_n'][:-1]])


def test_rosbags_decodes_every_message_of_every_topic(run):
    # rclpy's bytes of runway, valve and airframe state (up to 8 undefined bytes after the
    # content) it refused as a size mismatch; the contract's codec ends with the content.
    with AnyReader([Path(run['path'])]) as reader:
        n = 0
        for conn, t_ns, raw in reader.messages():
            m = reader.deserialize(raw, conn.msgtype)
            assert t_ns == (m.clock if conn.topic == topics.CLOCK else m.header.stamp).sec * \
                1_000_000_000 + (m.clock if conn.topic == topics.CLOCK else m.header.stamp).nanosec
            n += 1
    assert n == sum(run['counts'].values())


def test_the_same_run_writes_the_same_message_bytes(run, tmp_path):
    path = tmp_path / 'again.mcap'
    write_offline_mcap(path, run['cfg'], simulate(run['cfg'], keep=True))
    again = read_run(path)
    for topic, rec in run['rec'].topics.items():
        assert again[topic].data == rec.data, topic  # padding is zero, not memory


def test_rosbags_typestore_decodes_with_the_stored_schema(run, assert_close):
    rec = run['rec'][topics.AIRFRAME_ACCEL]
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(rec.definition, rec.type_name))
    msgs = [store.deserialize_cdr(data, rec.type_name) for data in rec.data]
    sig = run['sig']
    assert_close([m.accel.linear.z for m in msgs], sig['bounce_accel_m_per_s2'])
    assert_close([m.accel.angular.y for m in msgs], sig['pitch_accel_rad_per_s2'])
    assert_close([m.accel.angular.x for m in msgs], sig['roll_accel_rad_per_s2'])


def test_run_config_overrides_the_config_metadata(tmp_path):
    cfg = _config(duration_s=0.02, settle_s=0.0)
    path = tmp_path / 'custom.mcap'
    write_offline_mcap(path, cfg, simulate(cfg, keep=True), run_config={'cli': ['--x', 1]})
    assert json.loads(read_run(path).metadata['gear_hil']['config']) == {'cli': ['--x', 1]}


def test_passive_run_records_neutral_valves(tmp_path):
    cfg = _config(mode='passive', duration_s=0.05, settle_s=0.0)
    res = simulate(cfg, keep=True)
    path = tmp_path / 'passive.mcap'
    counts = write_offline_mcap(path, cfg, res)
    assert counts[topics.AIRFRAME_STATE] == 50
    rec = read_run(path)
    for g in GEARS:
        assert [m.position[0] for m in rec.decode(topics.valve_topic(g))] == [0.0] * 50


def test_refuses_an_existing_file_and_leaves_it_unchanged(run, tmp_path):
    path = tmp_path / 'exists.mcap'
    path.write_bytes(b'precious bytes')
    with pytest.raises(RecordingExistsError, match='never overwritten') as err:
        write_offline_mcap(path, run['cfg'], run['res'])
    assert isinstance(err.value, FileExistsError)
    assert path.read_bytes() == b'precious bytes'
    with pytest.raises(FileExistsError):  # the module's own output, too
        write_offline_mcap(run['path'], run['cfg'], run['res'])
    assert read_run(run['path']).counts == run['counts']


def test_refuses_a_run_that_was_not_kept(tmp_path):
    cfg = _config(duration_s=0.02, settle_s=0.0)
    path = tmp_path / 'unkept.mcap'
    with pytest.raises(ValueError, match='keep=True'):
        write_offline_mcap(path, cfg, simulate(cfg))
    assert not path.exists()


def test_refuses_a_batch(tmp_path):
    cfg = _config(duration_s=0.02, settle_s=0.0)
    path = tmp_path / 'batch.mcap'
    res = simulate(cfg, batch=2, keep=True)
    assert res.rows is not None
    with pytest.raises(ValueError, match='single run'):
        write_offline_mcap(path, cfg, res)
    assert not path.exists()


def test_with_the_imu_the_file_holds_each_gears_imu_sample_as_the_plant_publishes_it(tmp_path):
    from gear_control.laws import LawSetup, load_law
    from gear_hil.analysis.signals import load, load_run
    from gear_sim import AirframePlant

    cfg = _config()
    spec = load_law('compensated-skyhook')
    res = simulate(cfg, keep=True, law=LawSetup(spec, spec.params()))
    path = tmp_path / 'imu.mcap'
    counts = write_offline_mcap(path, cfg, res, imu=True, law=LawSetup(spec, spec.params()))
    n = cfg.n_steps
    assert list(read_run(path).topics) == list(topics.recorded_topics(imu=True, state=True))
    assert all(counts[t] == n for t in topics.IMU_TOPICS)
    # The plant stepped again with the run's commands: its IMU reading at each t_k.
    plant, runway = AirframePlant(cfg.plant, cfg.dt_s), res.signals
    want = np.empty((n, 3))
    for k in range(n):
        want[k] = plant.attachment_accel()
        plant.step(res.valve_command_m[k], [runway[f'{g}_elevation_m'][k] for g in GEARS],
                   [runway[f'{g}_elevation_rate_m_per_s'][k] for g in GEARS])
    arrays, signals = load_run(path), load(path).signals
    for i, g in enumerate(GEARS):
        imu = arrays[topics.imu_topic(g)]
        assert np.array_equal(imu.stamp_ns, arrays[topics.strut_topic(g)].stamp_ns)
        z = imu['linear_acceleration'][:, 2]
        np.testing.assert_allclose(z - 9.80665, want[:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(signals[f'attachment_accel.{g}'].values, want[:, i],
                                   rtol=0, atol=1e-9)
        assert np.array_equal(imu['orientation'][0], [0.0, 0.0, 0.0, 1.0])
    assert np.abs(want).max() > 0.1
    # rosbags reads it as a sensor_msgs/Imu in the gear's frame.
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conn = [c for c in reader.connections if c.topic == '/gear/left_main/imu']
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conn)]
    assert len(msgs) == n and msgs[5].header.frame_id == 'left_main_attachment'
    assert msgs[5].linear_acceleration.z == arrays['/gear/left_main/imu'][
        'linear_acceleration'][5, 2]
    assert msgs[5].orientation_covariance[0] == -1.0


# -- controller state (contract v1.2) ---------------------------------------------------------

@pytest.mark.parametrize('i, gear', list(enumerate(GEARS)))
def test_controller_state_is_the_pids_terms_and_the_command_it_sent(run, i, gear):
    from gear_control.pid import PID_TERMS
    from gear_control.state import SAFETY_TERMS

    msgs = run['rec'].decode(topics.controller_state_topic(gear))
    names = PID_TERMS + SAFETY_TERMS
    assert all(tuple(m.name) == names for m in msgs)
    assert all(len(m.velocity) == len(m.effort) == 0 for m in msgs)
    v = np.array([m.position for m in msgs])
    col = {n: v[:, j] for j, n in enumerate(names)}
    np.testing.assert_array_equal(col['command_m'], run['res'].valve_command_m[:, i])
    np.testing.assert_array_equal(col['output_m'], col['command_m'])
    assert np.all(col['safe_position'] == 0.0) and np.all(col['reference_m'] == 0.0)
    # e = r - s of the sample the controller read: the strut signal, to round-off.
    np.testing.assert_allclose(col['error_m'], -run['sig'][f'{gear}_strut_m'], rtol=0,
                               atol=1e-15)  # the stroke is ~1e-3 m
    np.testing.assert_allclose(col['p_term_m'] + col['i_term_m'] + col['d_term_m'],
                               col['unsaturated_m'], rtol=1e-12, atol=1e-18)
    assert set(np.unique(col['saturated'])) <= {0.0, 1.0}


def test_a_law_s_controller_state_and_a_passive_run_s(tmp_path):
    from gear_control.laws import LawSetup, load_law
    from gear_control.state import SAFETY_TERMS
    from gear_hil.sim.lqr import TERMS

    cfg = _config(duration_s=0.05, settle_s=0.0)
    spec = load_law('lqr')
    law = LawSetup(spec, spec.params())
    res = simulate(cfg, keep=True, law=law)
    path = tmp_path / 'lqr.mcap'
    write_offline_mcap(path, cfg, res, law=law)
    msgs = read_run(path).decode(topics.controller_state_topic('nose'))
    assert [tuple(m.name) for m in msgs] == [TERMS + SAFETY_TERMS] * 50
    assert [m.position[-2] for m in msgs] == list(res.valve_command_m[:, 0])
    passive = _config(mode='passive', duration_s=0.05, settle_s=0.0)
    path = tmp_path / 'passive.mcap'
    write_offline_mcap(path, passive, simulate(passive, keep=True))
    for m in read_run(path).decode(topics.controller_state_topic('right_main')):
        assert np.isnan(m.position[:-2]).all() and list(m.position[-2:]) == [0.0, 1.0]


def test_another_laws_run_is_refused_before_anything_is_written(tmp_path):
    from gear_control.laws import LawSetup, load_law

    cfg = _config(duration_s=0.05, settle_s=0.0)
    spec = load_law('skyhook')
    res = simulate(cfg, keep=True, law=LawSetup(spec, spec.params()))
    path = tmp_path / 'wrong.mcap'
    with pytest.raises(ValueError, match='at step 1 .*pass the law of the run'):
        write_offline_mcap(path, cfg, res)  # the PID's controllers would not command that
    assert not path.exists()
    counts = write_offline_mcap(path, cfg, res, state=False)  # no state: nothing to check
    assert not set(counts) & set(topics.CONTROLLER_STATE_TOPICS)
    assert list(read_run(path).topics) == list(topics.recorded_topics())
