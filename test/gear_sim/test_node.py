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

"""Tests of gear_sim.node: plant_node against the offline AirframePlant, and its safety."""

import math
import time

from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_sim import AirframePlant, OUTPUTS, PlantParams, ROW
from gear_sim.node import PlantNode
import numpy as np
import pytest

DT = 0.001
N_STEPS = 10
OFFSET = (2e-4, -1e-4, 3e-4)


class CountingPlant(PlantNode):
    """A plant_node that counts the inputs it has handled."""

    def __init__(self, **kwargs):
        self.runways_seen = self.valves_seen = 0
        super().__init__(**kwargs)

    def _on_runway(self, msg):
        self.runways_seen += 1
        super()._on_runway(msg)

    def _on_valve(self, i, msg):
        self.valves_seen += 1
        super()._on_valve(i, msg)


def command(i, s):
    """Return the peer controllers' command: a gain times s plus a per-gear offset."""
    return 0.25 * s + OFFSET[i]


def excitation(k):
    """Return the runway elevation and rate under each gear at t_k."""
    phase = np.array([0.0, 1.0, 2.0])
    return (0.002 * np.sin(0.3 * k + phase),
            0.002 * 0.3 / DT * np.cos(0.3 * k + phase))


class Peer:
    """Acts as runway_node and the three pid_nodes, and records what the plant publishes."""

    def __init__(self, ros, valves=GEARS, answer=True, withhold=(), duplicate=(), reply=None):
        self.node = ros.peer('plant_peer')
        self.reply = reply or (lambda k, i, s: command(i, s))  # None: no answer
        pub = itf.publisher_factory(self.node, False)
        sub = itf.subscription_factory(self.node, False)
        self.pub_runway = pub(itf.RUNWAY)
        self.pub_valve = {g: pub(itf.valve_topic(g)) for g in valves}
        self.answer, self.withhold, self.duplicate = answer, set(withhold), set(duplicate)
        self.pending = []
        self.clock, self.state, self.accel, self.diag = [], [], [], []
        self.strut = {g: [] for g in GEARS}
        sub(itf.CLOCK, lambda m: self.clock.append(itf.from_stamp(m.clock)))
        for i, g in enumerate(GEARS):
            sub(itf.strut_topic(g), lambda m, i=i, g=g: self._on_strut(i, g, m))
        sub(itf.AIRFRAME_STATE, self.state.append)
        sub(itf.AIRFRAME_ACCEL, self.accel.append)
        sub(itf.DIAGNOSTICS, self.diag.append)

    def add_valve(self, gear):
        """Create the missing valve publisher of ``gear``."""
        self.pub_valve[gear] = itf.publisher_factory(self.node, False)(itf.valve_topic(gear))

    def _on_strut(self, i, gear, msg):
        t_ns = itf.from_stamp(msg.header.stamp)
        values = itf.strut_values(gear, msg)
        self.strut[gear].append((t_ns, *values))
        if not self.answer:
            return
        k = round(t_ns / (DT * 1e9))
        value = self.reply(k, i, values[0])
        if value is None:
            return
        cmd = value(gear, t_ns) if callable(value) else itf.valve_msg(gear, t_ns, value)
        if (k, i) in self.withhold:
            self.pending.append((gear, cmd))
            return
        self.pub_valve[gear].publish(cmd)
        if (k, i) in self.duplicate:
            self.pub_valve[gear].publish(itf.valve_msg(gear, t_ns, -0.001))

    def release(self):
        """Publish the withheld commands."""
        for gear, cmd in self.pending:
            self.pub_valve[gear].publish(cmd)
        self.pending.clear()

    def matched(self):
        """Return whether every publisher of this peer knows a reader."""
        return all(p.get_subscription_count() >= 1
                   for p in [self.pub_runway, *self.pub_valve.values()])

    def send_runway(self, n):
        """Publish the runway excitation of steps 0..n-1."""
        for k in range(n):
            self.pub_runway.publish(itf.runway_msg(itf.step_time_ns(k, DT), *excitation(k)))

    def state_stamps(self):
        """Return the stamps of the /airframe/state messages received so far."""
        return [itf.from_stamp(m.header.stamp) for m in self.state]


def stamps(n):
    """Return the stamps t_0 .. t_(n-1), in ns."""
    return [itf.step_time_ns(k, DT) for k in range(n)]


def test_plant_waits_for_every_peer_then_publishes_t0(ros):
    plant = ros.build(CountingPlant, duration_s=N_STEPS * DT, dt_s=DT)
    peer = Peer(ros, valves=GEARS[:2], answer=False)

    def others_connected():
        return (plant.sub_runway.get_publisher_count() >= 1
                and all(s.get_publisher_count() >= 1 for s in plant.sub_valve[:2])
                and all(p.get_subscription_count() >= 1 for p in plant.pub_strut)
                and plant.pub_clock.get_subscription_count() >= 1)

    assert ros.spin_until(others_connected)
    # The plant's matched events name the one endpoint without its peer: it does not start.
    assert ros.spin_until(lambda: plant.peers.missing() == [itf.valve_topic(GEARS[2])])
    assert not plant.loop.started and peer.clock == [] and peer.strut['nose'] == []

    peer.add_valve(GEARS[2])
    assert ros.spin_until(lambda: peer.clock and all(peer.strut[g] for g in GEARS))
    assert plant.loop.started
    assert peer.clock == [0]
    for g in GEARS:
        assert peer.strut[g] == [(0, 0.0, 0.0, 0.0)]
    # Nothing to step on: no runway sample and no command yet.
    assert plant.loop.core.step_index == 0 and peer.state == []


def test_lockstep_run_matches_the_offline_plant(ros):
    plant = ros.build(CountingPlant, duration_s=N_STEPS * DT, dt_s=DT)
    peer = Peer(ros, withhold={(3, 2)}, duplicate={(3, 0)})
    assert ros.spin_until(peer.matched)
    peer.send_runway(N_STEPS)

    # Step 3 holds the runway sample and two of its three commands (the nose one twice,
    # the repeat a duplicate whatever its value): it must not advance.
    assert ros.spin_until(lambda: plant.runways_seen == N_STEPS
                          and plant.valves_seen == 3 * 3 + 2 + 1
                          and len(peer.state) == 3 and len(peer.accel) == 3)
    assert plant.loop.core.step_index == 3 and plant.loop.gate.missing() == ['command 2']
    assert peer.state_stamps() == stamps(3)
    assert peer.clock == stamps(4)
    assert not plant.done.done()

    peer.release()
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS
                          and len(peer.accel) == N_STEPS)
    assert plant.done.result() is True
    assert plant.loop.core.step_index == N_STEPS
    assert peer.clock == stamps(N_STEPS)       # no sample published past the end
    assert peer.state_stamps() == stamps(N_STEPS)
    assert [itf.from_stamp(m.header.stamp) for m in peer.accel] == stamps(N_STEPS)
    assert plant.loop.gate.duplicates == 1 and plant.loop.gate.stale == 0

    ref = AirframePlant(PlantParams(), DT)
    row = np.zeros(ROW)
    for k in range(N_STEPS):
        t_ns = itf.step_time_ns(k, DT)
        s, sd = ref.strut()
        held = row[ROW - 3:].copy()          # the force held over [t_(k-1), t_k)
        for i, g in enumerate(GEARS):
            t, s_msg, sd_msg, q_msg = peer.strut[g][k]
            assert t == t_ns
            np.testing.assert_allclose([s_msg, sd_msg, q_msg], [s[i], sd[i], held[i]],
                                       rtol=1e-12, atol=0.0)
        cmd = np.array([command(i, peer.strut[g][k][1]) for i, g in enumerate(GEARS)])
        ref.step(cmd, *excitation(k), record=row)
        state, accel = itf.airframe_messages(t_ns, dict(zip(OUTPUTS, ref.outputs(row).values)))
        got_state, got_accel = peer.state[k], peer.accel[k]
        assert list(got_state.name) == itf.AIRFRAME_JOINTS
        np.testing.assert_allclose(got_state.position, state.position, rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(got_state.velocity, state.velocity, rtol=1e-12, atol=0.0)
        got = [got_accel.accel.linear.z, got_accel.accel.angular.y, got_accel.accel.angular.x]
        want = [accel.accel.linear.z, accel.accel.angular.y, accel.accel.angular.x]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)
    # The run really exercised the plant: forces acted and the airframe moved.
    assert all(peer.strut[g][k][3] != 0.0 for g in GEARS for k in range(1, N_STEPS))
    assert all(abs(v) > 0.0 for v in peer.state[-1].position)

    assert ros.spin_until(lambda: any(
        kv.key == 'step' and kv.value == str(N_STEPS)
        for m in peer.diag for kv in m.status[0].values))
    last = {kv.key: kv.value for kv in peer.diag[-1].status[0].values}
    assert last == {'step': str(N_STEPS), 'steps_total': str(N_STEPS), 'duplicates': '1',
                    'stale': '0'}
    assert math.isclose(itf.from_stamp(peer.diag[-1].header.stamp) * 1e-9, N_STEPS * DT)


@pytest.mark.parametrize('name, value', [
    ('duration_s', 0.0),
    ('recorders', -1),
    ('dt_s', 'fast'),
    ('plant.actuator.supply_pressure_pa', -1.0),
    ('on_controller_loss', 'ignore'),
    ('start_time_s', 31.0),
    ('emulator.latency_steps', -1),
])
def test_bad_parameter_is_a_parameter_error_naming_it(ros, name, value):
    with pytest.raises(ParameterError) as info:
        ros.build(PlantNode, **{name: value})
    assert info.value.field == name


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_real_time_steps_on_its_own_thread_to_absolute_deadlines(ros):
    n = 100
    plant = ros.build(PlantNode, duration_s=n * DT, dt_s=DT, realtime=True, realtime_priority=0)
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)
    peer.send_runway(n)
    assert ros.spin_until(lambda: plant.loop.started)
    stepper = plant._stepper
    assert stepper is not None and stepper.name == 'plant-step'
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == n)
    assert plant.done.result() is True and getattr(plant, 'exit_code', 0) == 0
    assert plant.loop.core.step_index == n
    assert peer.state_stamps() == stamps(n)
    timing = plant.loop.telemetry.summary()
    assert timing['steps'] == n
    # Deadlines are absolute: step n - 1 cannot start before start + (n - 1) dt.
    assert stepper.deadlines.step == n
    assert time.perf_counter() >= stepper.deadlines.start_s + (n - 1) * DT
    plant.close()
    assert not stepper.is_alive()


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_a_failure_in_real_time_stepping_ends_the_node_with_code_1(ros):
    plant = ros.build(PlantNode, duration_s=100 * DT, dt_s=DT, realtime=True,
                      realtime_priority=0)
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)

    def broken(*args, **kwargs):
        raise FloatingPointError('state went non-finite')

    plant.loop.core.step = broken
    assert ros.spin_until(lambda: plant.done.done())
    assert plant.done.result() is False and plant.exit_code == 1
    plant.close()
    assert not plant._stepper.is_alive()


def _statuses(peer):
    """Return every plant_node status received: (level, message, values)."""
    return [(int.from_bytes(st.level, 'little'), st.message,
             {kv.key: kv.value for kv in st.values})
            for m in peer.diag for st in m.status if st.name == 'plant_node: step loop']


def _efforts(peer, gear):
    """Return the strut effort (active force held until t_k) of each sample of ``gear``."""
    return [e for (_, _, _, e) in peer.strut[gear]]


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_real_time_silent_and_stale_controllers_get_the_safe_position(ros):
    # 100 Hz, so that the peer (Python, in the test's executor) keeps up: the stamps it
    # sees are 10 of its DT apart.
    n, dt, slow = 60, 10 * DT, 10

    def reply(k, i, s):
        if i == 2 or (i == 0 and k // slow >= 20):
            return None          # right_main never answers; nose stops after step 19
        return command(i, s)

    plant = ros.build(PlantNode, duration_s=n * dt, dt_s=dt, realtime=True,
                      realtime_priority=0, command_timeout_s=5 * dt)
    peer = Peer(ros, reply=reply)
    assert ros.spin_until(peer.matched)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == n)
    assert plant.done.result() is True
    counts = plant.loop.guard.counts
    # right_main never had a command: the safe position, no active force, every step.
    assert counts['missing'][2] == n
    assert _efforts(peer, 'right_main') == [0.0] * n
    # nose: its last command is stamped <= 19; more than 5 steps later it is stale.
    assert counts['stale'][0] >= n - 25
    assert all(e == 0.0 for e in _efforts(peer, 'nose')[26:])
    assert any(e != 0.0 for e in _efforts(peer, 'nose')[:20])
    assert sum(e != 0.0 for e in _efforts(peer, 'left_main')) > n // 2
    assert ros.spin_until(lambda: any(v.get('step') == str(n) for _, _, v in _statuses(peer)))
    st = _statuses(peer)
    stale = [s for s in st if s[2].get('cause') == 'stale' and s[2].get('gear') == 'nose']
    assert stale and stale[-1][0] == itf.ERROR and 'nose: stale valve command' in stale[-1][1]
    assert int(stale[-1][2]['step']) <= 25
    level, message, values = [s for s in st if s[2].get('step') == str(n)][-1]
    assert level == itf.ERROR and 'safe position' in message and 'right_main' in message
    assert values['missing_right_main'] == str(n)
    assert int(values['stale_nose']) == counts['stale'][0]
    plant.close()


def test_lockstep_non_finite_command_is_the_safe_position_for_that_step(ros):
    def reply(k, i, s):
        return math.nan if (k, i) == (3, 1) else command(i, s)

    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT)
    peer = Peer(ros, reply=reply)
    assert ros.spin_until(peer.matched)
    peer.send_runway(N_STEPS)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS)
    assert plant.done.result() is True
    left = _efforts(peer, 'left_main')
    assert left[4] == 0.0                        # the force held over step 3
    assert all(left[k] != 0.0 for k in (1, 2, 3, 5, 6))
    assert all(e != 0.0 for e in _efforts(peer, 'nose')[1:])
    assert plant.loop.guard.counts['non_finite'].tolist() == [0, 1, 0]
    assert all(np.isfinite(m.position).all() for m in peer.state)
    assert ros.spin_until(lambda: len(_statuses(peer)) >= 3)
    st = _statuses(peer)
    assert (itf.ERROR, 'left_main: non_finite valve command, safe position',
            {'gear': 'left_main', 'step': '3', 'cause': 'non_finite'}) in st
    assert (itf.OK, 'left_main: valve commands applied again',
            {'gear': 'left_main', 'step': '4'}) in st


def _bad_names(msg):
    """Return ``msg`` with joint names that are no gear's."""
    msg.name = ['a'] * len(msg.name)
    return msg


def _two_positions(gear, t_ns):
    """Return a valve message of ``gear`` at t_ns with two positions instead of one."""
    msg = itf.valve_msg(gear, t_ns, 1e-4)
    msg.position = [1e-4, 2e-4]
    return msg


def test_lockstep_malformed_messages_are_counted_not_fatal(ros, capfd):
    def reply(k, i, s):
        if (k, i) == (3, 1):
            return _two_positions
        if (k, i) == (5, 2):
            return lambda gear, t_ns: _bad_names(itf.valve_msg(gear, t_ns, 1e-4))
        return command(i, s)

    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT)
    peer = Peer(ros, reply=reply)
    assert ros.spin_until(peer.matched)
    short = itf.runway_msg(itf.step_time_ns(2, DT), *excitation(2))
    short.velocity = list(short.velocity)[:2]
    peer.pub_runway.publish(short)
    peer.pub_runway.publish(_bad_names(itf.runway_msg(itf.step_time_ns(4, DT),
                                                      *excitation(9))))
    peer.pub_runway.publish(b'\x00\x01\x00\x00 no JointState')  # raw bytes: dropped too
    peer.send_runway(N_STEPS)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS)
    assert plant.done.result() is True
    # The malformed runway samples were dropped: the good ones that followed are no
    # duplicates, and step 4 ran on its own excitation.
    assert plant.loop.gate.duplicates == 0 and plant.loop.inputs.malformed == 5
    # A malformed command is a non-finite one: the safe position for that step.
    assert plant.loop.guard.counts['non_finite'].tolist() == [0, 1, 1]
    assert _efforts(peer, 'left_main')[4] == 0.0 and _efforts(peer, 'right_main')[6] == 0.0
    assert ros.spin_until(lambda: any(v.get('step') == str(N_STEPS)
                                      for _, _, v in _statuses(peer)))
    last = [s for s in _statuses(peer) if s[2].get('step') == str(N_STEPS)][-1]
    assert last[2]['malformed'] == '5' and last[2]['non_finite_left_main'] == '1'
    plant.close()
    err = capfd.readouterr().err
    assert sum('malformed message' in line for line in err.splitlines()) == 1


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_real_time_malformed_valve_message_is_a_non_finite_command(ros):
    n, dt = 30, 10 * DT

    def reply(k, i, s):
        return _two_positions if i == 1 else command(i, s)

    plant = ros.build(PlantNode, duration_s=n * dt, dt_s=dt, realtime=True,
                      realtime_priority=0)
    peer = Peer(ros, reply=reply)
    assert ros.spin_until(peer.matched)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == n)
    assert plant.done.result() is True
    assert plant.loop.inputs.malformed > 0 and plant.loop.guard.counts['non_finite'][1] > 0
    assert _efforts(peer, 'left_main') == [0.0] * n
    plant.close()


@pytest.mark.parametrize('on_loss', ['fail', 'passive'])
def test_lockstep_runway_timeout_ends_the_run_with_one_clear_error(ros, capfd, on_loss):
    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT, controller_timeout_s=0.3,
                      on_controller_loss=on_loss)
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)
    peer.send_runway(5)                     # runway_node stops after step 4
    assert ros.spin_until(lambda: plant.done.done())
    assert plant.done.result() is False and plant.exit_code == 1
    assert plant.loop.core.step_index == 5 and plant.loop.gate.missing() == ['runway']
    text = 'no runway sample from runway_node at step 5 (t = 0.005 s) within 0.3 s'
    assert ros.spin_until(lambda: any(s[1] == text for s in _statuses(peer)))
    assert [(s[0], s[2]) for s in _statuses(peer) if s[1] == text] == [
        (itf.ERROR, {'step': '5', 'lost': 'runway'})]
    plant.close()
    errors = [line for line in capfd.readouterr().err.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and errors[0].endswith(text)


def _silent_after(step, gear_index):
    def reply(k, i, s):
        return None if i == gear_index and k >= step else command(i, s)
    return reply


def test_lockstep_controller_timeout_ends_the_run_with_one_clear_error(ros, capfd):
    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT, controller_timeout_s=0.3)
    peer = Peer(ros, reply=_silent_after(5, 2))
    assert ros.spin_until(peer.matched)
    peer.send_runway(N_STEPS)
    assert ros.spin_until(lambda: plant.done.done())
    assert plant.done.result() is False and plant.exit_code == 1
    assert plant.loop.core.step_index == 5 and len(peer.state) <= 5
    text = ('no valve command from pid for gear right_main at step 5 (t = 0.005 s) '
            'within 0.3 s')
    assert ros.spin_until(lambda: any(s[1] == text for s in _statuses(peer)))
    assert [s[0] for s in _statuses(peer) if s[1] == text] == [itf.ERROR]
    plant.close()
    err = capfd.readouterr().err
    assert [line for line in err.splitlines() if '[ERROR]' in line] == [
        f'[ERROR] {line.split("[ERROR] ", 1)[1]}' for line in err.splitlines()
        if text in line]
    assert sum(text in line for line in err.splitlines()) == 1


def test_lockstep_controller_loss_passive_finishes_every_step_with_that_gear_passive(ros):
    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT, controller_timeout_s=0.3,
                      on_controller_loss='passive')
    peer = Peer(ros, reply=_silent_after(5, 2))
    assert ros.spin_until(peer.matched)
    peer.send_runway(N_STEPS)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS)
    assert plant.done.result() is True and getattr(plant, 'exit_code', 0) == 0
    assert peer.state_stamps() == stamps(N_STEPS)          # every step published
    assert peer.clock == stamps(N_STEPS)
    right = _efforts(peer, 'right_main')
    assert all(right[k] != 0.0 for k in range(1, 6))
    assert right[6:] == [0.0] * (N_STEPS - 6)                # passive from step 5 on
    assert plant.loop.guard.counts['lost'].tolist() == [0, 0, N_STEPS - 5]
    assert set(plant.loop.gate.passive) == {2}
    assert ros.spin_until(lambda: any(s[1].startswith('no valve command from pid for gear '
                                                      'right_main at step 5')
                                      for s in _statuses(peer)))
    assert ros.spin_until(lambda: any(s[2].get('step') == str(N_STEPS)
                                      for s in _statuses(peer)))
    last = [s for s in _statuses(peer) if s[2].get('step') == str(N_STEPS)][-1]
    assert last[0] == itf.ERROR and last[2]['lost_right_main'] == str(N_STEPS - 5)


def test_lockstep_a_controller_that_answers_again_is_taken_back(ros):
    def reply(k, i, s):
        return None if (k, i) == (4, 0) else command(i, s)   # nose misses step 4 only

    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT, controller_timeout_s=0.3,
                      on_controller_loss='passive')
    peer = Peer(ros, reply=reply)
    assert ros.spin_until(peer.matched)
    peer.send_runway(N_STEPS)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS)
    assert plant.done.result() is True
    assert plant.loop.gate.passive == {} and plant.loop.gate.resumed == 1
    lost = plant.loop.guard.counts['lost'][0]
    assert 1 <= lost <= 2                  # step 4, and step 5 if its answer came late
    nose = _efforts(peer, 'nose')
    assert nose[5] == 0.0 and all(e != 0.0 for e in nose[4 + lost + 1:])


def test_start_time_continues_the_timeline(ros):
    k0, n = 6, N_STEPS
    plant = ros.build(PlantNode, duration_s=n * DT, dt_s=DT, start_time_s=k0 * DT)
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)
    for k in range(k0, n):
        peer.pub_runway.publish(itf.runway_msg(itf.step_time_ns(k, DT), *excitation(k)))
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == n - k0)
    assert plant.done.result() is True
    assert peer.clock == [itf.step_time_ns(k, DT) for k in range(k0, n)]
    assert peer.state_stamps() == [itf.step_time_ns(k, DT) for k in range(k0, n)]
    assert [t for t, *_ in peer.strut['nose']] == peer.clock
    assert plant.loop.core.step_index == n


def test_emulator_publishes_quantised_noisy_and_late_measurements(ros):
    q = 1e-6
    plant = ros.build(PlantNode, duration_s=N_STEPS * DT, dt_s=DT, **{
        'emulator.enabled': True, 'emulator.latency_steps': 2, 'emulator.strut_quantum_m': q,
        'emulator.strut_rate_noise_std_m_per_s': 1e-3, 'emulator.seed': 3,
        'emulator.dropout_probability': 0.3})
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)
    peer.send_runway(N_STEPS)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS)
    assert plant.done.result() is True
    # Lockstep holds a dropped sample instead of losing it: every step is answered.
    assert all(len(peer.strut[g]) == N_STEPS for g in GEARS)
    assert plant.loop.emulator.dropouts.sum() > 0
    # The exact strut travel and rate at each step, from the state the plant published.
    g_t = plant.loop.core._g_t
    exact_s = np.array([np.asarray(m.position) @ g_t for m in peer.state])
    exact_sd = np.array([np.asarray(m.velocity) @ g_t for m in peer.state])
    held, noise = 0, []
    for i, g in enumerate(GEARS):
        got_s = [v for (_, v, _, _) in peer.strut[g]]
        got_sd = [v for (_, _, v, _) in peer.strut[g]]
        assert all(abs(v / q - round(v / q)) < 1e-6 for v in got_s)   # quantised
        for k in range(3, N_STEPS):
            want = round(exact_s[k - 2, i] / q) * q   # the value of two steps earlier
            if got_s[k] != want:
                held += 1
                assert (got_s[k], got_sd[k]) == (got_s[k - 1], got_sd[k - 1])  # a dropout
            else:
                noise.append(got_sd[k] - exact_sd[k - 2, i])
    assert held > 0
    noise = np.array(noise)
    assert np.all(noise != 0.0) and np.all(np.abs(noise) < 5e-3)   # std 1e-3


@pytest.mark.realtime  # timing matters: make test runs it alone
def test_emulator_in_real_time_does_not_publish_dropped_samples(ros):
    n, dt = 40, 10 * DT
    plant = ros.build(PlantNode, duration_s=n * dt, dt_s=dt, realtime=True, realtime_priority=0,
                      **{'emulator.enabled': True, 'emulator.dropout_probability': 0.4,
                         'emulator.seed': 11})
    peer = Peer(ros, answer=False)
    assert ros.spin_until(peer.matched)
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == n)
    dropped = plant.loop.emulator.dropouts
    assert dropped.min() > 0                      # seed 11 drops some of every gear's
    assert ros.spin_until(lambda: all(len(peer.strut[g]) == n - dropped[i]
                                      for i, g in enumerate(GEARS)))
    assert len(peer.clock) == n                   # the clock is not a sensor: all of it
    plant.close()
