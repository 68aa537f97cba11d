"""Tests of runway_gen.node: runway_node publishes the offline excitation ahead of /clock."""


import numpy as np
import pytest

from gear_hil import interfaces as itf
from gear_hil.errors import ParameterError
from gear_sim.params import AirframeParams
from runway_gen.generator import RunwayGenerator
from runway_gen.node import RunwayNode
from runway_gen.params import RunwayParams

DT = 0.001
DEADLINE_S = 10.0


class CountingRunway(RunwayNode):
    """A runway_node that counts the /clock messages it has handled."""

    def __init__(self, **kwargs):
        self.clocks = 0
        super().__init__(**kwargs)

    def _on_clock(self, msg):
        super()._on_clock(msg)
        self.clocks += 1


class ClockPeer:
    """Publishes /clock and collects /runway/excitation."""

    def __init__(self, ros, runway):
        self.node = ros.peer('clock_peer')
        self.pub = itf.publisher_factory(self.node, False)(itf.CLOCK)
        self.got = []
        itf.subscription_factory(self.node, False)(
            itf.RUNWAY, lambda m: self.got.append((itf.from_stamp(m.header.stamp),
                                                   *itf.runway_arrays(m))))
        # Matched both ways (each writer knows its reader): nothing sent from now on is lost.
        assert ros.spin_until(lambda: self.pub.get_subscription_count() >= 1
                              and runway.pub.get_subscription_count() >= 1)

    def clock(self, k):
        """Publish /clock at t_k."""
        self.pub.publish(itf.clock_msg(itf.step_time_ns(k, DT)))

    def stamps(self):
        """Return the stamps received so far, in ns."""
        return [t for t, _, _ in self.got]


def check_against_offline(got, runway):
    """Check that the received samples equal the offline generator's, bit for bit."""
    block = RunwayGenerator(runway, DT, AirframeParams().wheelbase_m).generate(len(got))
    assert [t for t, _, _ in got] == [itf.step_time_ns(k, DT) for k in range(len(got))]
    np.testing.assert_array_equal(np.array([e for _, e, _ in got]), block.elevation_m)
    np.testing.assert_array_equal(np.array([r for _, _, r in got]), block.rate_m_per_s)


def test_clock_releases_lookahead_samples_equal_to_the_offline_generator(ros):
    node = ros.build(CountingRunway, **{'runway.seed': 11, 'lookahead_steps': 5,
                                        'duration_s': 0.012, 'dt_s': DT})
    peer = ClockPeer(ros, node)
    stamps = [itf.step_time_ns(k, DT) for k in range(12)]

    peer.clock(0)
    assert ros.spin_until(lambda: node.clocks == 1 and len(peer.got) >= 5)
    assert peer.stamps() == stamps[:5] and node.sent == 5

    peer.clock(0)            # a repeated clock releases nothing
    peer.clock(3)            # up to step 3 + 5 - 1
    assert ros.spin_until(lambda: node.clocks == 3 and len(peer.got) >= 8)
    assert peer.stamps() == stamps[:8] and node.sent == 8

    peer.clock(10)           # capped at duration_s / dt = 12 samples
    peer.clock(11)
    peer.clock(50)
    assert ros.spin_until(lambda: node.clocks == 6 and len(peer.got) >= 12)
    assert node.n_steps == 12 and node.sent == 12
    assert peer.stamps() == stamps
    check_against_offline(peer.got, RunwayParams(seed=11))


def test_runway_parameters_reach_the_generator(ros):
    params = {'runway.seed': 3, 'runway.grade': 'B', 'runway.speed_m_per_s': 5.0,
              'runway.tracks': 'delayed', 'runway.coherence': 0.5, 'lookahead_steps': 20}
    node = ros.build(CountingRunway, **params)
    peer = ClockPeer(ros, node)
    peer.clock(0)
    assert ros.spin_until(lambda: len(peer.got) >= 20)
    runway = RunwayParams(seed=3, grade='B', speed_m_per_s=5.0, tracks='delayed',
                          coherence=0.5)
    assert node.cfg.runway == runway
    check_against_offline(peer.got, runway)


@pytest.mark.parametrize('name, value', [
    ('runway.grade', 'F'),
    ('runway.seed', -1),
    ('runway.sigma_m', 0.01),          # only allowed with grade custom
    ('lookahead_steps', 0),
    ('duration_s', 0.0),
    ('wheelbase_m', 'long'),
])
def test_bad_parameter_is_a_parameter_error_naming_it(ros, name, value):
    with pytest.raises(ParameterError) as info:
        ros.build(RunwayNode, **{name: value})
    assert info.value.field == name
