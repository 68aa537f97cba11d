"""Tests of gear_hil.analysis: recordings as arrays, and their RMS table."""

import math

from geometry_msgs.msg import AccelStamped
import numpy as np
import pytest
from rclpy.serialization import serialize_message

from gear_hil import analysis
from gear_hil import interfaces as itf
from gear_hil import topics
from gear_hil.export import write_offline_mcap
from gear_hil.params import from_mapping
from gear_hil.recording import McapWriter
from gear_hil.simulate import SimConfig, simulate

GEARS = ('nose', 'left_main', 'right_main')
POSITIONS = ['bounce_m', 'pitch_rad', 'roll_rad', 'nose_unsprung_m', 'left_main_unsprung_m',
             'right_main_unsprung_m']
VELOCITIES = ['bounce_velocity_m_per_s', 'pitch_velocity_rad_per_s', 'roll_velocity_rad_per_s',
              'nose_unsprung_velocity_m_per_s', 'left_main_unsprung_velocity_m_per_s',
              'right_main_unsprung_velocity_m_per_s']
SETTLE_S = 0.2
TOL = 1e-12


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """A short active run (0.6 s, settle 0.2 s), written once and loaded with load_run."""
    cfg = from_mapping(SimConfig, {'mode': 'active', 'duration_s': 0.6, 'settle_s': SETTLE_S,
                                   'runway': {'grade': 'D', 'speed_m_per_s': 18.0,
                                              'seed': 11}})
    res = simulate(cfg, keep=True)
    path = tmp_path_factory.mktemp('analysis') / 'run.mcap'
    write_offline_mcap(path, cfg, res)
    return {'cfg': cfg, 'res': res, 'sig': res.signals, 'path': path,
            'arrays': analysis.load_run(path), 'table': analysis.rms_table(path, SETTLE_S)}


def _close(actual, expected):
    np.testing.assert_allclose(actual, expected, rtol=0, atol=TOL)


def test_load_run_returns_every_step_topic_in_contract_order(run):
    arrays = run['arrays']
    assert list(arrays) == list(topics.STEP_TOPICS)
    n = run['cfg'].n_steps
    expected = np.arange(n, dtype=np.int64) * 1_000_000
    for topic, a in arrays.items():
        assert isinstance(a, analysis.TopicArrays)
        assert a.stamp_ns.dtype == np.int64
        assert np.array_equal(a.stamp_ns, expected), topic


def test_field_shapes(run):
    arrays, n = run['arrays'], run['cfg'].n_steps
    assert arrays[topics.CLOCK].fields == {}
    assert arrays[topics.RUNWAY]['position'].shape == (n, 3)
    assert arrays[topics.RUNWAY]['effort'].shape == (n, 0)
    assert arrays[topics.AIRFRAME_STATE]['velocity'].shape == (n, 6)
    for g in GEARS:
        assert arrays[topics.strut_topic(g)]['effort'].shape == (n, 1)
        assert arrays[topics.valve_topic(g)]['position'].shape == (n, 1)
        assert arrays[topics.valve_topic(g)]['velocity'].shape == (n, 0)
    assert set(arrays[topics.AIRFRAME_ACCEL].fields) == {'bounce', 'pitch', 'roll'}
    assert arrays[topics.AIRFRAME_ACCEL]['bounce'].shape == (n,)
    with pytest.raises(KeyError):
        arrays[topics.AIRFRAME_ACCEL]['yaw']


def test_airframe_arrays_equal_the_simulator_signals(run):
    st, sig = run['arrays'][topics.AIRFRAME_STATE], run['sig']
    for j in range(6):
        _close(st['position'][:, j], sig[POSITIONS[j]])
        _close(st['velocity'][:, j], sig[VELOCITIES[j]])


def test_acceleration_arrays_equal_the_simulator_signals(run):
    acc, sig = run['arrays'][topics.AIRFRAME_ACCEL], run['sig']
    _close(acc['bounce'], sig['bounce_accel_m_per_s2'])
    _close(acc['pitch'], sig['pitch_accel_rad_per_s2'])
    _close(acc['roll'], sig['roll_accel_rad_per_s2'])
    assert np.abs(acc['bounce']).max() > 0.1  # a real signal, not zeros


@pytest.mark.parametrize('gear', GEARS)
def test_strut_arrays_equal_the_simulator_signals(run, gear):
    st, sig = run['arrays'][topics.strut_topic(gear)], run['sig']
    _close(st['position'][:, 0], sig[f'{gear}_strut_m'])
    _close(st['velocity'][:, 0], sig[f'{gear}_strut_rate_m_per_s'])


@pytest.mark.parametrize('gear', GEARS)
def test_strut_effort_is_the_active_force_of_the_previous_step(run, gear):
    effort = run['arrays'][topics.strut_topic(gear)]['effort'][:, 0]
    force = run['sig'][f'{gear}_active_force_n']
    assert effort[0] == 0.0
    _close(effort[1:], force[:-1])
    assert np.abs(force).max() > 100.0


@pytest.mark.parametrize('i, gear', list(enumerate(GEARS)))
def test_valve_arrays_equal_the_simulator_commands(run, i, gear):
    cmd = run['arrays'][topics.valve_topic(gear)]['position'][:, 0]
    _close(cmd, run['res'].valve_command_m[:, i])
    assert np.abs(cmd).max() > 0.0


def test_runway_arrays_equal_the_simulator_signals(run):
    rw, sig = run['arrays'][topics.RUNWAY], run['sig']
    for i, g in enumerate(GEARS):
        _close(rw['position'][:, i], sig[f'{g}_elevation_m'])
        _close(rw['velocity'][:, i], sig[f'{g}_elevation_rate_m_per_s'])


def test_rms_table_equals_the_simulator_rms(run):
    table, ref = run['table'], run['res'].rms()
    shared = set(table) & set(ref)
    assert shared == {'bounce_accel', 'pitch_accel', 'roll_accel', 'bounce_disp',
                      'pitch_disp', 'roll_disp', 'strut_travel'}
    assert set(table) == shared
    for key in shared:
        if isinstance(ref[key], dict):
            assert set(table[key]) == set(ref[key]) == set(GEARS)
            for g in GEARS:
                assert table[key][g] == pytest.approx(ref[key][g], rel=1e-12, abs=0), (key, g)
        else:
            assert table[key] == pytest.approx(ref[key], rel=1e-12, abs=0), key
            assert table[key] > 0.0


def test_rms_by_hand_after_settle(run):
    acc = run['arrays'][topics.AIRFRAME_ACCEL]
    x = [float(v) for t, v in zip(acc.stamp_ns.tolist(), acc['bounce'].tolist())
         if t >= 200_000_000]
    assert len(x) == run['cfg'].n_steps - run['cfg'].settle_steps == 400
    by_hand = math.sqrt(math.fsum(v * v for v in x) / len(x))
    assert run['table']['bounce_accel'] == pytest.approx(by_hand, rel=1e-12)
    assert run['res'].rms()['bounce_accel'] == pytest.approx(by_hand, rel=1e-12)
    # the settle window matters: the whole run gives another value
    whole = math.sqrt(math.fsum(v * v for v in acc['bounce'].tolist()) / 600)
    assert analysis.rms_table(run['path'], 0.0)['bounce_accel'] == pytest.approx(whole,
                                                                                 rel=1e-12)
    assert whole != pytest.approx(by_hand, rel=1e-6)


def test_load_run_topic_selection_skips_absent_topics(run):
    sel = analysis.load_run(run['path'], [topics.AIRFRAME_ACCEL, '/not/recorded',
                                          topics.DIAGNOSTICS])
    assert list(sel) == [topics.AIRFRAME_ACCEL, topics.DIAGNOSTICS]
    assert np.array_equal(sel[topics.AIRFRAME_ACCEL]['roll'],
                          run['arrays'][topics.AIRFRAME_ACCEL]['roll'])
    diag = sel[topics.DIAGNOSTICS]  # registered in the file, no message
    assert diag.stamp_ns.shape == (0,) and diag.fields == {}


def test_load_run_orders_messages_by_stamp(tmp_path):
    path = tmp_path / 'shuffled.mcap'
    order = [3, 0, 2, 1, 2]  # out of order, step 2 twice
    with McapWriter(path) as w:
        w.add_channel(topics.AIRFRAME_ACCEL, topics.TOPICS[topics.AIRFRAME_ACCEL])
        w.add_channel(topics.CLOCK, topics.TOPICS[topics.CLOCK])
        for n, k in enumerate(order):
            t_ns = k * 1_000_000
            msg = itf.accel_msg(t_ns, float(k), 10.0 * k + n, -float(k))
            w.write(topics.AIRFRAME_ACCEL, serialize_message(msg), 1000 - n)  # log time unused
            w.write(topics.CLOCK, serialize_message(itf.clock_msg(t_ns)), 1000 - n)
    arrays = analysis.load_run(path)
    assert list(arrays) == [topics.CLOCK, topics.AIRFRAME_ACCEL]
    acc = arrays[topics.AIRFRAME_ACCEL]
    assert acc.stamp_ns.tolist() == [0, 1_000_000, 2_000_000, 2_000_000, 3_000_000]
    assert acc['bounce'].tolist() == [0.0, 1.0, 2.0, 2.0, 3.0]
    assert acc['pitch'].tolist() == [1.0, 13.0, 22.0, 24.0, 30.0]  # ties keep file order
    assert acc['roll'].tolist() == [-0.0, -1.0, -2.0, -2.0, -3.0]
    assert arrays[topics.CLOCK].stamp_ns.tolist() == acc.stamp_ns.tolist()


def test_accel_type_is_read_field_by_field(tmp_path):
    path = tmp_path / 'one.mcap'
    msg = AccelStamped()
    msg.header.stamp = itf.to_stamp(5_000_000_123)
    msg.accel.linear.z, msg.accel.angular.y, msg.accel.angular.x = 1.0, 2.0, 3.0
    msg.accel.linear.x, msg.accel.angular.z = 99.0, 98.0  # not part of the contract
    with McapWriter(path) as w:
        w.add_channel(topics.AIRFRAME_ACCEL, topics.TOPICS[topics.AIRFRAME_ACCEL])
        w.write(topics.AIRFRAME_ACCEL, serialize_message(msg), 0)
    acc = analysis.load_run(path)[topics.AIRFRAME_ACCEL]
    assert acc.stamp_ns.tolist() == [5_000_000_123]
    assert {k: v.tolist() for k, v in acc.fields.items()} == {
        'bounce': [1.0], 'pitch': [2.0], 'roll': [3.0]}
