"""Tests of gear_sim.node: plant_node in lockstep against the offline AirframePlant."""

import math
import time

import numpy as np
import pytest

from gear_hil import interfaces as itf
from gear_hil.errors import ParameterError
from gear_sim import GEARS, OUTPUTS, ROW, AirframePlant, PlantParams
from gear_sim.node import PlantNode

DT = 0.001
N_STEPS = 10
DEADLINE_S = 10.0
OFFSET = (2e-4, -1e-4, 3e-4)


class CountingPlant(PlantNode):
    """A plant_node that counts the peer checks and the inputs it has handled."""

    def __init__(self, **kwargs):
        self.wait_calls = self.runways_seen = self.valves_seen = 0
        super().__init__(**kwargs)

    def _wait_for_peers(self):
        self.wait_calls += 1
        super()._wait_for_peers()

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

    def __init__(self, ros, valves=GEARS, answer=True, withhold=(), duplicate=()):
        self.node = ros.peer('plant_peer')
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
        cmd = itf.valve_msg(gear, t_ns, command(i, values[0]))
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
    calls = plant.wait_calls
    assert ros.spin_until(lambda: plant.wait_calls >= calls + 2)
    assert not plant.started and peer.clock == [] and peer.strut['nose'] == []

    peer.add_valve(GEARS[2])
    assert ros.spin_until(lambda: peer.clock and all(peer.strut[g] for g in GEARS))
    assert plant.started
    assert peer.clock == [0]
    for g in GEARS:
        assert peer.strut[g] == [(0, 0.0, 0.0, 0.0)]
    # Nothing to step on: no runway sample and no command yet.
    assert plant.core.step_index == 0 and peer.state == []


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
    assert plant.core.step_index == 3 and plant.gate.missing() == ['command 2']
    assert peer.state_stamps() == stamps(3)
    assert peer.clock == stamps(4)
    assert not plant.done.done()

    peer.release()
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == N_STEPS
                          and len(peer.accel) == N_STEPS)
    assert plant.done.result() is True
    assert plant.core.step_index == N_STEPS
    assert peer.clock == stamps(N_STEPS)       # no sample published past the end
    assert peer.state_stamps() == stamps(N_STEPS)
    assert [itf.from_stamp(m.header.stamp) for m in peer.accel] == stamps(N_STEPS)
    assert plant.gate.duplicates == 1 and plant.gate.stale == 0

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
])
def test_bad_parameter_is_a_parameter_error_naming_it(ros, name, value):
    with pytest.raises(ParameterError) as info:
        ros.build(PlantNode, **{name: value})
    assert info.value.field == name


def test_real_time_steps_on_its_own_thread_to_absolute_deadlines(ros):
    n = 100
    plant = ros.build(PlantNode, duration_s=n * DT, dt_s=DT, realtime=True, realtime_priority=0)
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)
    peer.send_runway(n)
    assert ros.spin_until(lambda: plant.started)
    stepper = plant._stepper
    assert stepper is not None and stepper.name == 'plant-step'
    assert ros.spin_until(lambda: plant.done.done() and len(peer.state) == n)
    assert plant.done.result() is True and getattr(plant, 'exit_code', 0) == 0
    assert plant.core.step_index == n
    assert peer.state_stamps() == stamps(n)
    timing = plant.telemetry.summary()
    assert timing['steps'] == n
    # Deadlines are absolute: step n - 1 cannot start before start + (n - 1) dt.
    assert stepper.deadlines.step == n
    assert time.perf_counter() >= stepper.deadlines.start_s + (n - 1) * DT
    plant.close()
    assert not stepper.is_alive()


def test_a_failure_in_real_time_stepping_ends_the_node_with_code_1(ros):
    plant = ros.build(PlantNode, duration_s=100 * DT, dt_s=DT, realtime=True,
                      realtime_priority=0)
    peer = Peer(ros)
    assert ros.spin_until(peer.matched)

    def broken(*args, **kwargs):
        raise FloatingPointError('state went non-finite')

    plant.core.step = broken
    assert ros.spin_until(lambda: plant.done.done())
    assert plant.done.result() is False and plant.exit_code == 1
    plant.close()
    assert not plant._stepper.is_alive()
