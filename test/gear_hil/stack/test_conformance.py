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

"""Tests of gear_hil.stack.conformance: the kit's pass/fail checks on collected arrays."""

import math

from gear_hil.base.gears import GEARS
from gear_hil.contract.conformance_plan import Limits, Plan
from gear_hil.contract.topics import (AIRFRAME_ACCEL, AIRFRAME_STATE, CLOCK, DIAGNOSTICS,
                                      strut_topic, TOPICS)
from gear_hil.stack.conformance import (check, Collected, Collector, kit_valve_topic, lag_drift_s,
                                        PLANT_TOPICS, settle_time)
import numpy as np
import pytest

RATE = 200.0
K = 2e10  # N/m^2: 0.5 mm -> 5 kN, as the default actuator


def fake_run(plan=None, *, fallback=True, sign=-1.0, slow=1.0, offset_ns=0, skip=0,
             nan_at=None, duplicate_at=None, missing=(), diagnostics=True,
             fallback_after_s=0.02, stall=None, late_commands=None, late_reads=None):
    """Collect what an ideal plant (options: one fault each) would show the kit.

    ``stall`` (start, length) in plant time: the kit froze; it reads the samples stamped
    then in a burst at its end and answers them late, so the plant, on time, has no fresh
    command and falls back. ``late_commands`` (start, length): the same fallback with the
    kit on time (the plant's fault). ``late_reads`` (start, length, steps): the kit reads
    those samples ``steps`` steps late, and the plant has no fresh command for them.
    """
    plan = plan or Plan(rate_hz=RATE)
    rec = Collector(plan)
    dt = plan.dt_s
    n = int(round(plan.duration_s / dt)) + 1
    gear = plan.gear
    last_cmd, last_cmd_t = 0.0, 0.0
    start_ns = 10_000_000_000  # the plant started 10 s before the kit
    for k in range(n):
        if skip and k % skip == 0 and k:
            continue
        stamp = start_ns + int(round(k * dt * 1e9)) + offset_ns
        if duplicate_at is not None and k == duplicate_at + 1:
            stamp -= int(round(dt * 1e9))
        wall = int(round(k * dt * 1e9 / slow)) + 5_000_000
        t = k * dt
        lost = None
        for window in (stall, late_commands, late_reads):
            if window is not None and window[0] <= t < window[0] + window[1]:
                lost = window
        if lost is late_reads and late_reads is not None:
            wall += int(round(late_reads[2] * dt * 1e9))
        if lost is stall and stall is not None:  # read as the stall ends, 0.02 ms apart,
            # the last just before the first sample after it (which is read on time)
            wall = int(round((stall[0] + stall[1]) * 1e9 + 5e6
                             - (stall[0] + stall[1] - t) / dt * 2e4))
        sent = plan.command(t)
        if sent is None:
            sent = 0.0001 * math.sin(t)
        if not math.isnan(sent) and lost is None:
            last_cmd, last_cmd_t = sent, t
        held = last_cmd if (not fallback or t - last_cmd_t < fallback_after_s) else 0.0
        effort = -sign * -K * held * abs(held)  # Q = force_sign K l|l|, force_sign = sign
        for g in GEARS:
            q = effort if g == gear else 10.0
            if nan_at is not None and k == nan_at and g == gear:
                q = math.nan
            if strut_topic(g) not in missing:
                rec.add(strut_topic(g), stamp, wall, (0.001, 0.0, q))
        if CLOCK not in missing:
            rec.add(CLOCK, stamp, wall, ())
        if AIRFRAME_STATE not in missing:
            rec.add(AIRFRAME_STATE, stamp, wall, (0.0,) * 12)
        if AIRFRAME_ACCEL not in missing:
            rec.add(AIRFRAME_ACCEL, stamp, wall, (0.0, 0.0, 0.0))
        if diagnostics and k % int(RATE) == 0:
            lost = plan.phase_at(t) == 'loss'
            rec.add_diagnostic(stamp, 'plant_node: step loop', 2 if lost else 0,
                               'commands lost' if lost else 'running')
        rec.add_diagnostic(stamp, 'pid_nose: safety', 2, 'pid fault')  # never the plant's
    for topic in PLANT_TOPICS:
        if topic not in missing and (topic != DIAGNOSTICS or diagnostics):
            rec.add_publishers(topic, [('plant_node', TOPICS[topic])])
    return rec.collected()


def test_an_ideal_plant_passes_every_check():
    report = check(fake_run())
    assert report.passed, report.table()
    names = [c.name for c in report.checks]
    assert len(names) == len(set(names))
    for expected in ('topic /gear/left_main/strut', 'stamps strictly increasing',
                     'stamps on the step grid', 'rate /clock', 'stamps track the wall clock',
                     'finite values', 'response to a +valve step', 'response to a -valve step',
                     'fallback when commands are lost', 'recovery when commands return',
                     'diagnostics published', 'command loss reported'):
        assert expected in names
    # Last command at 2.495 s, held 20 ms: ~0 N from 2.515 s, 15 ms into the loss.
    assert '15 ms' in report['fallback when commands are lost'].measured
    assert report.table().endswith('PASS')


def test_a_plant_holding_the_last_command_fails_only_the_fallback():
    report = check(fake_run(fallback=False))
    assert report.failed() == ['fallback when commands are lost']
    assert 'never went to ~0 N' in report['fallback when commands are lost'].measured
    assert report.table().endswith('FAIL')


def test_a_slow_fallback_fails_with_its_measured_time():
    report = check(fake_run(fallback_after_s=0.3))
    assert report.failed() == ['fallback when commands are lost']
    assert '300 ms' in report['fallback when commands are lost'].measured


def test_the_wrong_force_sign_fails_the_step_responses():
    report = check(fake_run(sign=+1.0))
    assert set(report.failed()) == {'response to a +valve step', 'response to a -valve step',
                                    'recovery when commands return'}
    # A kit told the rig's porting (force_sign +1) passes it.
    plan = Plan(rate_hz=RATE, limits=Limits(force_sign=1.0))
    assert check(fake_run(plan, sign=+1.0)).passed


@pytest.mark.parametrize('kw, name', [
    ({'offset_ns': 1_500_000}, 'stamps on the step grid'),
    ({'duplicate_at': 100}, 'stamps strictly increasing'),
    ({'nan_at': 50}, 'finite values'),
    ({'skip': 10}, 'rate /gear/left_main/strut'),
    ({'slow': 0.8}, 'stamps track the wall clock'),
    ({'diagnostics': False}, 'diagnostics published'),
    ({'missing': (AIRFRAME_ACCEL,)}, 'topic /airframe/accel'),
    ({'missing': (CLOCK,)}, 'rate /clock'),
])
def test_each_fault_fails_its_named_check(kw, name):
    report = check(fake_run(**kw))
    assert name in report.failed(), report.table()


def test_a_wrong_type_in_the_graph_fails_the_topic_check():
    c = fake_run()
    pubs = dict(c.publishers)
    pubs[strut_topic('nose')] = (('bridge', 'std_msgs/msg/Float64'),
                                 ('plant_node', 'sensor_msgs/msg/JointState'))
    report = check(c.replace(publishers=pubs))
    assert report.failed() == ['topic /gear/nose/strut']
    assert 'std_msgs/msg/Float64' in report['topic /gear/nose/strut'].measured


def test_malformed_messages_fail_the_field_check():
    plan = Plan(rate_hz=RATE)
    rec = Collector(plan)
    rec.add(strut_topic('nose'), 0, 0, None)
    rec.add(strut_topic('nose'), 5_000_000, 5_000_000, (0.0, 0.0, 0.0))
    report = check(rec.collected())
    assert not report['names and field lengths'].passed
    assert '/gear/nose/strut: 1 malformed' in report['names and field lengths'].measured


def test_nothing_received_fails_everything_but_never_raises():
    report = check(Collector(Plan(rate_hz=RATE)).collected())
    assert not report.passed
    # All but the optional IMU, which no message is a plant without.
    assert report.failed() == [c.name for c in report.checks][:-1]
    assert report.checks[-1].name == 'airframe IMU (v1.1, optional)'


def test_the_record_round_trips_through_plain_arrays():
    c = fake_run(fallback=False)
    arrays = c.to_arrays()
    assert all(isinstance(v, np.ndarray) and v.dtype != object for v in arrays.values())
    back = Collected.from_arrays(arrays)
    assert back.plan == c.plan and back.t0_ns == c.t0_ns
    assert back.diagnostics == c.diagnostics and back.publishers == c.publishers
    for topic, s in c.series.items():
        np.testing.assert_array_equal(back.series[topic].values, s.values)
        np.testing.assert_array_equal(back.series[topic].stamp_ns, s.stamp_ns)
    assert check(back).failed() == check(c).failed()
    with pytest.raises(ValueError, match='not a conformance record'):
        Collected.from_arrays({'x': np.zeros(1)})


def test_kit_valve_topic_is_under_the_kit_prefix():
    assert kit_valve_topic('nose') == '/conformance/gear/nose/valve_cmd'


def test_settle_time_is_from_the_window_start_to_the_last_failure():
    t = np.arange(10) * 0.1
    ok = np.array([0, 0, 1, 0, 1, 1, 1, 1, 1, 1], bool)
    assert settle_time(t, ok, 0.0, 1.0) == pytest.approx(0.4)
    assert settle_time(t, ok, 0.45, 1.0) == pytest.approx(0.05)
    assert settle_time(t, ok, 0.0, 0.35) is None  # fails at the end of its window
    assert settle_time(t, ok, 2.0, 3.0) is None   # no sample


def test_lag_drift_ignores_receiver_delay_but_sees_a_slow_clock():
    stamps = np.arange(0, 3_000_000_000, 5_000_000)
    wall = stamps.copy()
    wall[100:150] += 300_000_000  # a receiver backlog, caught up within the second
    assert lag_drift_s(stamps, wall) == pytest.approx(0.0)
    slow = (stamps / 0.9).astype(np.int64)
    assert lag_drift_s(stamps, slow) > 0.2
    assert math.isnan(lag_drift_s(stamps[:1], wall[:1]))


def test_kit_backlog_measures_the_receivers_own_delay():
    from gear_hil.stack.conformance import kit_backlog_s

    c = fake_run()
    assert kit_backlog_s(c) == pytest.approx(0.0)
    s = c.series[strut_topic(c.plan.gear)]
    wall = s.wall_ns.copy()
    wall[200:400] += 250_000_000
    late = c.replace(series={**c.series, strut_topic(c.plan.gear): type(s)(
        s.stamp_ns, wall, s.values)})
    assert kit_backlog_s(late) == pytest.approx(0.25)
    assert kit_backlog_s(Collector(Plan()).collected()) == 0.0


def test_every_check_is_documented_in_hardware_md():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[3] / 'docs' / 'hardware.md').read_text()
    for c in check(fake_run()).checks:
        name = c.name.split(' /')[0]  # 'topic <t>', 'rate <t>'
        assert (f'`{name}' in doc) or (name in doc), name
    for topic in PLANT_TOPICS:
        for g in GEARS:
            topic = topic.replace(g, '<g>')
        assert f'`{topic}`' in doc, topic


def test_a_short_gap_in_a_step_response_passes_a_long_one_fails():
    c = fake_run()
    s = c.series[strut_topic(c.plan.gear)]
    t = (s.stamp_ns - c.t0_ns) * 1e-9

    def with_gap(start, end):
        values = s.values.copy()
        values[(t >= start) & (t < end), 2] = 0.0  # the plant fell back for a while
        return check(c.replace(series={**c.series, strut_topic(c.plan.gear): type(s)(
            s.stamp_ns, s.wall_ns, values)}))

    short = with_gap(1.3, 1.33)   # 6 % of the +step window
    assert short.passed, short.table()
    assert 'held on 94.0 %' in short['response to a +valve step'].measured
    long = with_gap(1.3, 1.4)     # 20 %
    assert long.failed() == ['response to a +valve step']
    late = with_gap(1.0, 1.2)     # first follows 200 ms after the step
    assert late.failed() == ['response to a +valve step']
    assert '200 ms' in late['response to a +valve step'].measured


def test_the_kit_stops_for_a_missing_sample_an_open_loop_or_a_stall():
    from gear_hil.contract.conformance_plan import Plan
    from gear_hil.stack.conformance import STALL_S, stop_reason

    plan = Plan(gear='nose')
    assert stop_reason(plan, 10.0, 5.0, None, False, [], 0.0) is None      # still starting
    assert stop_reason(plan, 10.0, 11.0, None, False, [], 0.0) == (
        'no sample on /gear/nose/strut within 10 s')
    assert stop_reason(plan, 10.0, 11.0, 0.1, False, ['nose'], 0.0) == (
        'loop not closed within 10 s: nobody subscribes to /gear/nose/valve_cmd')
    assert stop_reason(plan, 10.0, 11.0, 0.1, False, [], 0.0).endswith(
        'a controller does not publish')
    assert stop_reason(plan, 10.0, 11.0, 0.1, True, [], 3.0) is None
    assert stop_reason(plan, 10.0, 11.0, STALL_S + 0.1, True, [], 3.25) == (
        f'/gear/nose/strut stopped for {STALL_S:g} s at 3.25 s of plant time')


def test_the_record_is_created_never_overwritten(tmp_path):
    from gear_hil.contract.conformance_plan import Plan
    from gear_hil.stack.conformance import write_record

    collected = Collected(plan=Plan(), series={}, publishers={})
    path = tmp_path / 'kit.npz'
    assert write_record(str(path), collected) is None and path.stat().st_size > 0
    before = path.read_bytes()
    assert write_record(str(path), collected) == (
        f'{path} exists; the record never overwrites a file, it was not written')
    assert path.read_bytes() == before
    assert write_record(str(tmp_path / 'no' / 'kit.npz'), collected).startswith(
        'cannot write the record to ')


def test_a_stall_of_the_loop_is_left_out_of_the_step_response_it_hit():
    # 0.2 s of the -step: the plant fell back on 37 of its 100 samples, for want of commands.
    # Left out: the 39 whose two previous answers (the contract's hold_steps) were late.
    report = check(fake_run(stall=(1.6, 0.2)))
    assert report.passed, report.table()
    assert 'held on 100.0 % of the 61 commanded in time' in report[
        'response to a -valve step'].measured
    # The same gap with the kit on time is the plant's: the check fails.
    report = check(fake_run(late_commands=(1.6, 0.2)))
    assert report.failed() == ['response to a -valve step']
    assert 'held on 63.0 %' in report['response to a -valve step'].measured


def test_a_step_response_hit_by_a_stall_is_timed_from_the_kits_first_step_command():
    # The kit froze from 0.1 s before the +step to 0.25 s into it, read the samples of the
    # stall in 1 ms and sent the step at once: 1 ms from its first step command (the fake
    # plant follows within its step).
    report = check(fake_run(stall=(0.9, 0.35)))
    assert report.passed, report.table()
    assert report['response to a +valve step'].measured.startswith('+0.5 mm: 1 ms, ')
    # The same late follow with the kit on time is the plant's: 250 ms.
    late = check(fake_run(late_commands=(0.9, 0.35)))
    assert late.failed() == ['response to a +valve step']
    assert '250 ms' in late['response to a +valve step'].measured
    # A fallback check on a stall at the end of the hold: the effort before the loss is
    # judged on the samples commanded in time.
    assert check(fake_run(stall=(2.35, 0.15))).passed


def test_a_step_response_commanded_late_on_most_samples_is_too_few_to_judge():
    report = check(fake_run(stall=(1.52, 0.4)))
    assert report.failed() == ['response to a -valve step']
    assert 'only 21 of 100 samples commanded in time, too few to judge the hold' in report[
        'response to a -valve step'].measured


def test_lateness_is_the_delay_beyond_the_best_lag_nearby():
    from gear_hil.stack.conformance import commanded_in_time, lateness_s

    stamps = np.arange(0, 3_000_000_000, 10_000_000)
    wall = stamps + 2_000_000
    wall[100:120] = wall[120] + np.arange(20) * 100_000   # read 200 ms late, in a burst
    late = lateness_s(stamps, wall)
    assert late[99] == pytest.approx(0.0) and late[121] == pytest.approx(0.0)
    assert late[100] == pytest.approx(0.2) and late[119] == pytest.approx(0.0119)
    on_time = commanded_in_time(stamps, wall, 0.01)
    assert not on_time[0]                                 # no sample before it
    assert list(np.flatnonzero(~on_time[1:]) + 1) == list(range(101, 121))
    # A slow drift of the plant's clock is not lateness, within the window.
    assert np.all(lateness_s(stamps, stamps + stamps // 1000) < 0.002)
    # Out-of-order stamps: the same lateness per message (the order check reports them).
    np.testing.assert_array_equal(lateness_s(stamps[::-1], wall[::-1]), late[::-1])
    assert len(lateness_s(stamps[:0], wall[:0])) == 0
    assert not commanded_in_time(stamps[:1], wall[:1], 0.01).any()


@pytest.mark.parametrize('name, check_name', [
    ('stalled_plant_minus.npz', 'response to a -valve step'),
    ('stalled_plant_plus.npz', 'fallback when commands are lost'),
])
def test_real_records_of_a_stalled_plant_pass(name, check_name):
    """Records of plant_node at 50 Hz frozen for 0.25 s every 1.3 s (SIGSTOP).

    Before samples commanded late were left out, they failed ``check_name``: the -step held
    on 79.2 % (as a CI run did once), no effort before the loss.
    """
    from pathlib import Path

    with np.load(Path(__file__).parent / 'data' / name) as arrays:
        c = Collected.from_arrays(dict(arrays))
    report = check(c)
    assert report.passed, report.table()
    assert 'commanded in time' in report[check_name.replace(
        'fallback when commands are lost', 'response to a +valve step')].measured


def test_a_bridge_that_cannot_hold_a_command_one_step_old_is_not_excused():
    # The kit reads 20 samples of the -step one step late. A bridge that keeps a command
    # for the contract's 2 steps has the one before; this one falls back at once.
    intolerant = fake_run(late_reads=(1.6, 0.1, 1.0), fallback_after_s=0.001)
    report = check(intolerant)
    assert report.failed() == ['response to a -valve step']
    assert 'held on 79.0 %' in report['response to a -valve step'].measured  # 21 of 100
    # Told the bridge need hold a command for one step only, the kit excuses it.
    plan = Plan(rate_hz=RATE, limits=Limits(hold_steps=1))
    assert check(intolerant.replace(plan=plan)).passed


def test_a_plant_clock_that_drifts_one_percent_is_not_read_as_lateness():
    c = fake_run(slow=0.99)   # 60 ms over the run: the wall-clock check allows 0.5 s
    report = check(c)
    assert report.passed, report.table()
    assert 'commanded in time' not in report['response to a +valve step'].measured


def test_the_sliding_minimum_is_the_minimum_of_each_window():
    from gear_hil.stack.conformance import _window_min

    x = np.random.default_rng(3).normal(size=1001)
    for size in (1, 2, 7, 1000, 1001):
        want = [x[i:i + size].min() for i in range(len(x))]
        np.testing.assert_array_equal(_window_min(x, size), want)


def _with_imu(c, z=9.80665 + 0.2, keep=1.0, malformed=0):
    """Add an IMU sample (specific force z) for the first ``keep`` of each gear's struts."""
    from gear_hil.contract.topics import imu_topic
    from gear_hil.stack.conformance import Series

    series = dict(c.series)
    for g in GEARS:
        s = c.series[strut_topic(g)]
        n = int(round(len(s) * keep))
        series[imu_topic(g)] = Series(s.stamp_ns[:n], s.wall_ns[:n], np.full((n, 1), z),
                                      malformed)
    return c.replace(series=series)


@pytest.mark.parametrize('kw, passed, needle', [
    (None, True, 'not published: laws that need the IMU'),
    ({}, True, 'left_main: 100.0 % paired, median z 10 m/s^2'),
    ({'z': 0.2}, False, 'median z 0.2 m/s^2'),            # gravity removed: off by 9.8
    ({'keep': 0.9}, False, '90.0 % paired'),               # an IMU sample lost in ten
    ({'malformed': 4}, False, '4 not in nose_attachment'),
])
def test_the_airframe_imu_is_optional_but_checked_when_published(kw, passed, needle):
    c = fake_run() if kw is None else _with_imu(fake_run(), **kw)
    report = check(c)
    got = report['airframe IMU (v1.1, optional)']
    assert got.passed is passed and needle in got.measured, got.measured
    assert report.passed is passed
    back = check(type(c).from_arrays(c.to_arrays()))['airframe IMU (v1.1, optional)']
    assert back == got  # kept in the record


def test_the_kit_keeps_the_imu_z_of_each_gear():
    from gear_hil.contract.topics import imu_topic

    rec = Collector(Plan(rate_hz=RATE))
    rec.add(imu_topic('nose'), 5, 6, (9.9,))
    rec.add(imu_topic('nose'), 7, 8, None)  # another frame: counted, not kept
    s = rec.collected().series[imu_topic('nose')]
    assert s.values.tolist() == [[9.9]] and s.malformed == 1


def test_the_kits_late_note_needs_a_backlog_and_a_plant_that_kept_time():
    from gear_hil.contract.topics import strut_topic
    from gear_hil.stack.conformance_run import KIT_LATE_NOTE, kit_late_note

    c = fake_run()
    assert kit_late_note(c) is None  # on time
    s = c.series[strut_topic(c.plan.gear)]
    wall = s.wall_ns.copy()
    wall[200:400] += 250_000_000  # the kit read 0.2 s of samples 0.25 s late
    late = c.replace(series={**c.series, strut_topic(c.plan.gear): type(s)(
        s.stamp_ns, wall, s.values)})
    assert kit_late_note(late).startswith(f"{KIT_LATE_NOTE} 250 ms behind the plant's stamps")
    drifting = fake_run(slow=0.9)  # stamps 10 % ahead of the wall clock: the plant's fault
    assert kit_late_note(drifting) is None
