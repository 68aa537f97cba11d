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

"""Tests of gear_hil.analysis.signals: recordings as arrays and signals, statistics, RMS table."""

import json
import math

from gear_hil.analysis import signals as analysis
from gear_hil.bag.writer import McapWriter
from gear_hil.base.errors import GearHilError, RecordingFormatError
from gear_hil.base.params import from_mapping
from gear_hil.contract import messages as itf, topics
from gear_hil.nodes.export import write_offline_mcap
from gear_hil.sim.simulate import SimConfig, simulate
from geometry_msgs.msg import AccelStamped
import numpy as np
import pytest
from rclpy.serialization import serialize_message

GEARS = ('nose', 'left_main', 'right_main')
POSITIONS = ['bounce_m', 'pitch_rad', 'roll_rad', 'nose_unsprung_m', 'left_main_unsprung_m',
             'right_main_unsprung_m']
VELOCITIES = ['bounce_velocity_m_per_s', 'pitch_velocity_rad_per_s', 'roll_velocity_rad_per_s',
              'nose_unsprung_velocity_m_per_s', 'left_main_unsprung_velocity_m_per_s',
              'right_main_unsprung_velocity_m_per_s']
SETTLE_S = 0.2


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Write a short active run of 0.6 s (settle 0.2 s) once and load it with load_run."""
    cfg = from_mapping(SimConfig, {'mode': 'active', 'duration_s': 0.6, 'settle_s': SETTLE_S,
                                   'runway': {'grade': 'D', 'speed_m_per_s': 18.0,
                                              'seed': 11}})
    res = simulate(cfg, keep=True)
    path = tmp_path_factory.mktemp('analysis') / 'run.mcap'
    write_offline_mcap(path, cfg, res)
    return {'cfg': cfg, 'res': res, 'sig': res.signals, 'path': path,
            'arrays': analysis.load_run(path), 'table': analysis.rms_table(path, SETTLE_S)}


def test_load_run_returns_every_step_topic_in_contract_order(run):
    arrays = run['arrays']
    assert list(arrays) == list(topics.step_topics(state=True))  # no IMU in a PID run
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


def test_airframe_arrays_equal_the_simulator_signals(run, assert_close):
    st, sig = run['arrays'][topics.AIRFRAME_STATE], run['sig']
    for j in range(6):
        assert_close(st['position'][:, j], sig[POSITIONS[j]])
        assert_close(st['velocity'][:, j], sig[VELOCITIES[j]])


def test_acceleration_arrays_equal_the_simulator_signals(run, assert_close):
    acc, sig = run['arrays'][topics.AIRFRAME_ACCEL], run['sig']
    assert_close(acc['bounce'], sig['bounce_accel_m_per_s2'])
    assert_close(acc['pitch'], sig['pitch_accel_rad_per_s2'])
    assert_close(acc['roll'], sig['roll_accel_rad_per_s2'])
    assert np.abs(acc['bounce']).max() > 0.1  # a real signal, not zeros


@pytest.mark.parametrize('gear', GEARS)
def test_strut_arrays_equal_the_simulator_signals(run, gear, assert_close):
    st, sig = run['arrays'][topics.strut_topic(gear)], run['sig']
    assert_close(st['position'][:, 0], sig[f'{gear}_strut_m'])
    assert_close(st['velocity'][:, 0], sig[f'{gear}_strut_rate_m_per_s'])


@pytest.mark.parametrize('gear', GEARS)
def test_strut_effort_is_the_active_force_of_the_previous_step(run, gear, assert_close):
    effort = run['arrays'][topics.strut_topic(gear)]['effort'][:, 0]
    force = run['sig'][f'{gear}_active_force_n']
    assert effort[0] == 0.0
    assert_close(effort[1:], force[:-1])
    assert np.abs(force).max() > 100.0


@pytest.mark.parametrize('i, gear', list(enumerate(GEARS)))
def test_valve_arrays_equal_the_simulator_commands(run, i, gear, assert_close):
    cmd = run['arrays'][topics.valve_topic(gear)]['position'][:, 0]
    assert_close(cmd, run['res'].valve_command_m[:, i])
    assert np.abs(cmd).max() > 0.0


def test_runway_arrays_equal_the_simulator_signals(run, assert_close):
    rw, sig = run['arrays'][topics.RUNWAY], run['sig']
    for i, g in enumerate(GEARS):
        assert_close(rw['position'][:, i], sig[f'{g}_elevation_m'])
        assert_close(rw['velocity'][:, i], sig[f'{g}_elevation_rate_m_per_s'])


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


# --------------------------------------------------------------------------- named signals

def test_run_has_named_signals_equal_to_the_simulator(run, assert_close):
    loaded = analysis.load(run['path'])
    sig, n = run['sig'], run['cfg'].n_steps
    assert loaded.finished and loaded.path == run['path']
    # Every signal but the airframe IMU's, which a PID run does not record, and each term of
    # each gear's controller state (v1.2).
    from gear_control.pid import PID_TERMS
    from gear_control.state import SAFETY_TERMS

    state = {analysis.controller_signal(g, t) for g in GEARS for t in PID_TERMS + SAFETY_TERMS}
    assert set(loaded.signals) == {n for n in analysis.SIGNALS
                                   if not n.startswith('attachment_accel.')} | state
    for name, ref in (('bounce_accel', 'bounce_accel_m_per_s2'), ('roll_disp', 'roll_rad'),
                      ('pitch_vel', 'pitch_velocity_rad_per_s'),
                      ('strut_travel.left_main', 'left_main_strut_m'),
                      ('runway.right_main', 'right_main_elevation_m'),
                      ('unsprung_disp.nose', 'nose_unsprung_m')):
        s = loaded[name]
        assert isinstance(s, analysis.Signal) and len(s) == n
        assert_close(s.values, sig[ref])
        np.testing.assert_allclose(s.time_s, np.arange(n) * 1e-3, rtol=1e-15, atol=0)
    assert loaded['bounce_accel'].unit == 'm/s^2' and loaded['pitch_accel'].unit == 'rad/s^2'
    assert_close(loaded['valve_cmd.right_main'].values, run['res'].valve_command_m[:, 2])
    # force: the effort of the strut sample at t_k is Q_{k-1}; the signal is Q_k at t_k
    force = loaded['force.nose']
    assert len(force) == n - 1 and force.stamp_ns[-1] == (n - 2) * 1_000_000
    assert_close(force.values, sig['nose_active_force_n'][:-1])
    assert loaded.config['settle_s'] == SETTLE_S and loaded.settle_s == SETTLE_S
    assert set(loaded.metadata) == {'gear_hil', 'gear_hil.counts', 'rosbag2'}
    assert all(d['library'] == 0 for d in loaded.decoders.values())


def test_signal_checks_its_shape():
    with pytest.raises(ValueError, match='1-D of one length'):
        analysis.Signal('x', 'm', np.zeros(3, np.int64), np.zeros(4))
    with pytest.raises(ValueError, match='int64'):
        analysis.Signal('x', 'm', np.zeros(3), np.zeros(3))
    s = analysis.Signal('x', 'm', np.array([0, 5, 10], np.int64) * 10**8, np.array([1., 2, 3]))
    assert s.after(0.5).values.tolist() == [2.0, 3.0]


def _sine_recording(path, amp, freq_hz, seconds, metadata=None, fs=1000.0):
    n = int(round(seconds * fs))
    t_ns = (np.arange(n) * round(1e9 / fs)).astype(np.int64)
    x = amp * np.sin(2 * np.pi * freq_hz * t_ns * 1e-9)
    with McapWriter(path, metadata=metadata or {}) as w:
        w.add_channel(topics.AIRFRAME_ACCEL, topics.TOPICS[topics.AIRFRAME_ACCEL])
        for k in range(n):
            w.write(topics.AIRFRAME_ACCEL,
                    serialize_message(itf.accel_msg(int(t_ns[k]), float(x[k]), 0.5 * x[k], 0.0)),
                    int(t_ns[k]))
    return x


def test_statistics_of_a_sine_by_hand(tmp_path):
    path = tmp_path / 'sine.mcap'
    amp, f = 3.0, 2.0
    _sine_recording(path, amp, f, 20.0)  # 40 whole periods, a sample on each crest
    loaded = analysis.load(path)
    assert set(loaded.signals) == {'bounce_accel', 'pitch_accel', 'roll_accel'}
    assert loaded.settle_s == analysis.DEFAULT_SETTLE_S and loaded.config is None
    table = analysis.analyze(loaded, settle_s=0.0)
    st = table.stats['bounce_accel']
    assert st.n == 20_000 and table.fs_hz == 1000.0
    assert st.rms == pytest.approx(amp / math.sqrt(2), rel=1e-12)
    assert st.peak == pytest.approx(amp, rel=1e-12)
    assert st.crest == pytest.approx(math.sqrt(2), rel=1e-12)
    # Welch, 8192-sample segments (0.122 Hz bins): the peak is the bin nearest 2 Hz, and
    # the area is the variance a^2/2 up to the leakage of a partial segment's Hann window
    df = st.psd_freq_hz[1] - st.psd_freq_hz[0]
    assert df == pytest.approx(1000.0 / 8192)
    assert abs(st.psd_peak_hz - f) <= df / 2
    assert np.sum(st.psd) * df == pytest.approx(amp ** 2 / 2, rel=2e-3)
    assert table.stats['pitch_accel'].rms == pytest.approx(0.5 * st.rms, rel=1e-12)
    assert math.isnan(table.stats['roll_accel'].crest)  # zero signal
    # ISO 2631-1 on a 2 Hz bounce: Wk(2 Hz) = 0.531 (Table 3), from 5 s on
    iso = analysis.analyze(loaded).comfort['bounce_accel']
    assert iso.weighting == 'Wk' and iso.rms == pytest.approx(0.531 * st.rms, rel=5e-3)
    assert set(table.nested('rms')) == {'bounce_accel', 'pitch_accel', 'roll_accel'}


def test_settle_default_comes_from_the_recording(tmp_path):
    path = tmp_path / 'meta.mcap'
    meta = {'gear_hil': {'config': json.dumps({'settle_s': 2.5, 'dt_s': 0.001})}}
    _sine_recording(path, 1.0, 2.0, 4.0, metadata=meta)
    loaded = analysis.load(path)
    table = analysis.analyze(loaded)
    assert table.settle_s == 2.5 and table.stats['bounce_accel'].n == 1500
    assert analysis.analyze(loaded, settle_s=1.0).stats['bounce_accel'].n == 3000
    with pytest.raises(ValueError, match='no sample'):
        analysis.analyze(loaded, settle_s=4.0)
    with pytest.raises(ValueError, match='>= 0'):
        analysis.analyze(loaded, settle_s=-1.0)


def test_slow_or_uneven_samples_skip_iso2631(tmp_path):
    path = tmp_path / 'slow.mcap'
    _sine_recording(path, 1.0, 1.0, 30.0, fs=100.0)
    table = analysis.analyze(analysis.load(path))
    assert table.comfort == {} and 'not above 200 Hz' in table.comfort_note
    assert table.stats['bounce_accel'].rms == pytest.approx(1 / math.sqrt(2), rel=1e-3)


def test_active_force_rms_lacks_only_the_last_step(run):
    table = analysis.analyze(analysis.load(run['path']), SETTLE_S)
    force = run['sig']['left_main_active_force_n'][run['cfg'].settle_steps:]
    n = len(force)
    rec = table.nested('rms')['active_force']['left_main']
    sim = run['res'].rms()['active_force']['left_main']
    assert rec ** 2 * (n - 1) + force[-1] ** 2 == pytest.approx(sim ** 2 * n, rel=1e-12)


def _bag(tmp_path, run, storage='mcap', files=None):
    bag = tmp_path / 'bag'
    bag.mkdir()
    names_ = files or ['part_0.mcap']
    for name in names_:
        if name.endswith('.mcap'):
            (bag / name).write_bytes(run['path'].read_bytes())
    (bag / 'metadata.yaml').write_text(
        'rosbag2_bagfile_information:\n  version: 5\n'
        f'  storage_identifier: {storage}\n  relative_file_paths:\n'
        + ''.join(f'    - {n}\n' for n in names_))
    return bag


def test_rosbag2_directory_loads_like_its_file(tmp_path, run):
    bag = _bag(tmp_path, run)
    assert analysis.rms_table(bag, SETTLE_S) == run['table']
    one, ref = analysis.load(bag), analysis.load(run['path'])
    assert one.path == bag and np.array_equal(one['roll_accel'].values, ref['roll_accel'].values)


def test_a_bag_folder_without_metadata_is_read_from_its_one_file(tmp_path, run):
    bag = _bag(tmp_path, run)  # as a killed recorder leaves it: no metadata.yaml yet
    (bag / 'metadata.yaml').unlink()
    assert analysis.rms_table(bag, SETTLE_S) == run['table']


def test_rosbag2_files_are_read_in_their_order(tmp_path, run):
    path = tmp_path / 'second.mcap'
    cfg = run['cfg']
    with McapWriter(path) as w:  # the next 10 steps of bounce acceleration
        w.add_channel(topics.AIRFRAME_ACCEL, topics.TOPICS[topics.AIRFRAME_ACCEL])
        for k in range(cfg.n_steps, cfg.n_steps + 10):
            w.write(topics.AIRFRAME_ACCEL, serialize_message(
                itf.accel_msg(k * 1_000_000, 7.0, 0.0, 0.0)), k * 1_000_000)
    bag = _bag(tmp_path, run, files=['a.mcap', 'b.mcap'])
    (bag / 'b.mcap').write_bytes(path.read_bytes())
    arrays = analysis.load_run(bag, [topics.AIRFRAME_ACCEL, topics.AIRFRAME_STATE])
    acc = arrays[topics.AIRFRAME_ACCEL]
    assert len(acc.stamp_ns) == cfg.n_steps + 10 and acc['bounce'][-10:].tolist() == [7.0] * 10
    assert len(arrays[topics.AIRFRAME_STATE].stamp_ns) == cfg.n_steps


@pytest.mark.parametrize('setup, match', [
    ('sqlite', "storage 'sqlite3' is not supported"),
    ('no metadata', 'without metadata.yaml and several .mcap files'),
    ('missing file', 'is missing'),
    ('garbled', 'not a rosbag2 metadata file'),
    ('not a mapping', 'not a rosbag2 metadata file'),
])
def test_unreadable_rosbag2_directories(tmp_path, run, setup, match):
    if setup == 'sqlite':
        bag = _bag(tmp_path, run, storage='sqlite3', files=['part_0.db3'])
    elif setup == 'missing file':
        bag = _bag(tmp_path, run, files=['part_0.mcap', 'part_1.mcap'])
        (bag / 'part_1.mcap').unlink()
    elif setup == 'no metadata':  # a killed writer's folder holds one file; this holds two
        bag = _bag(tmp_path, run, files=['part_0.mcap', 'part_1.mcap'])
        (bag / 'metadata.yaml').unlink()
    else:
        bag = _bag(tmp_path, run)
        if setup == 'garbled':
            (bag / 'metadata.yaml').write_text('{[ not yaml')
        else:
            (bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: mcap\n')
    with pytest.raises(RecordingFormatError, match=match):
        analysis.load(bag)


def test_missing_path(tmp_path):
    with pytest.raises(analysis.RunNotFoundError, match='no such file'):
        analysis.load_run(tmp_path / 'nope.mcap')
    assert issubclass(analysis.RunNotFoundError, (GearHilError, FileNotFoundError))


# --------------------------------------------------------------------------- controller state

def test_controller_state_signals_and_their_statistics(run):
    loaded = analysis.load(run['path'])
    sig, settle = run['sig'], SETTLE_S
    error = loaded[analysis.controller_signal('left_main', 'error_m')]
    assert error.unit == 'm' and len(error) == run['cfg'].n_steps
    np.testing.assert_allclose(error.values, -sig['left_main_strut_m'], rtol=0, atol=1e-15)
    assert loaded[analysis.controller_signal('nose', 'saturated')].unit == '1'
    table = analysis.analyze(loaded)
    assert set(table.controller) == set(GEARS)
    for i, g in enumerate(GEARS):
        row = table.controller[g]
        keep = slice(int(round(settle / 1e-3)), None)
        s = sig[f'{g}_strut_m'][keep]
        # RMS error = RMS strut travel (r = 0): what the statistics table says, to round-off.
        assert row['rms.error_m'] == pytest.approx(table.stats[f'strut_travel.{g}'].rms,
                                                   rel=1e-12)
        assert row['rms.error_m'] == pytest.approx(np.sqrt(np.mean(s ** 2)), rel=1e-12)
        cmd = run['res'].valve_command_m[keep, i]
        assert row['rms.command_m'] == pytest.approx(np.sqrt(np.mean(cmd ** 2)), rel=1e-12)
        assert row['samples'] == len(s) and row['safe_position_share'] == 0.0
        sat = loaded[analysis.controller_signal(g, 'saturated')].after(settle).values
        assert row['saturated_share'] == np.mean(sat == 1.0)
    assert 0.0 < table.controller['left_main']['saturated_share'] < 1.0  # the mains clip


def test_load_with_signals_reads_the_controller_state_only_when_asked(run):
    few = analysis.load(run['path'], signals=analysis.RESPONSES.values())
    assert not any(n.startswith('controller_state.') for n in few.signals)
    assert analysis.analyze(few).controller == {}
    more = analysis.load(run['path'], signals=analysis.RESPONSES.values(),
                         controller_state=True)
    assert set(analysis.analyze(more).controller) == set(GEARS)


@pytest.mark.parametrize('term, unit', [('error_m', 'm'), ('force_demand_n', 'N'),
                                        ('velocity_estimate_m_per_s', 'm/s'),
                                        ('saturated', '1'), ('command_a', 'A'),
                                        ('gain_n_s_per_m', 'N s/m'), ('accel_m_per_s2', 'm/s^2')])
def test_term_units_come_from_the_si_suffix(term, unit):
    assert analysis.term_unit(term) == unit


def test_a_terms_rms_is_over_its_finite_samples_and_says_how_many_were_left_out(run):
    import dataclasses

    from gear_hil.cli.analyze import controller_state_doc

    loaded = analysis.load(run['path'])
    name = analysis.controller_signal('left_main', 'error_m')
    sig = loaded[name]
    values = sig.values.copy()
    after = np.flatnonzero(sig.stamp_ns >= int(round(SETTLE_S * 1e9)))
    gone = after[::4]  # one sample in four decided by the safety layer: the law's terms NaN
    values[gone] = np.nan
    signals = {**loaded.signals, name: dataclasses.replace(sig, values=values)}
    row = analysis.analyze(dataclasses.replace(loaded, signals=signals)).controller['left_main']
    kept = np.delete(values, gone)[after[0]:]
    assert math.isfinite(row['rms.error_m'])
    assert row['rms.error_m'] == pytest.approx(np.sqrt(np.mean(kept ** 2)), rel=1e-12)
    assert row['error_m.left_out_share'] == len(gone) / len(after)
    assert row['samples'] == len(after)
    assert 'p_term_m.left_out_share' not in row  # every sample of the others is finite
    doc = controller_state_doc(loaded, 'left_main', row)  # analyze --json
    assert doc['error_m.left_out_share'] == len(gone) / len(after)
