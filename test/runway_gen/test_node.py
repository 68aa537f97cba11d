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

"""Tests of runway_gen.node: runway_node publishes the offline excitation ahead of /clock."""


from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_sim.params import AirframeParams
import numpy as np
import pytest
from runway_gen.generator import RunwayGenerator
from runway_gen.node import RunwayNode
from runway_gen.params import RunwayParams

DT = 0.001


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


def test_a_runway_started_mid_run_publishes_from_the_current_step(ros):
    # A restarted runway_node whose first /clock is t_700 continues the same runway there.
    node = ros.build(CountingRunway, **{'runway.seed': 4, 'lookahead_steps': 5,
                                        'duration_s': 2.0, 'dt_s': DT})
    peer = ClockPeer(ros, node)
    peer.clock(700)
    assert ros.spin_until(lambda: node.clocks == 1 and len(peer.got) >= 5)
    peer.clock(701)
    assert ros.spin_until(lambda: node.clocks == 2 and len(peer.got) >= 6)
    assert peer.stamps() == [itf.step_time_ns(k, DT) for k in range(700, 706)]
    offline = RunwayGenerator(RunwayParams(seed=4), DT, AirframeParams().wheelbase_m)
    block = offline.generate(706)
    np.testing.assert_array_equal(np.array([e for _, e, _ in peer.got]),
                                  block.elevation_m[700:])
    np.testing.assert_array_equal(np.array([r for _, _, r in peer.got]),
                                  block.rate_m_per_s[700:])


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


def test_profile_csv_replaces_the_random_runway(ros, tmp_path):
    from runway_gen import bump_profile, ProfileRunway, write_profile_csv

    speed, n = 18.0, 12
    wheelbase = AirframeParams().wheelbase_m
    profile = bump_profile(0.05, 0.1, 0.02, end_m=1.0)
    path = write_profile_csv(profile, tmp_path / 'bump.csv')
    node = ros.build(CountingRunway, **{'profile_csv': str(path), 'lookahead_steps': n,
                                        'duration_s': n * DT, 'dt_s': DT,
                                        'runway.speed_m_per_s': speed})
    peer = ClockPeer(ros, node)
    peer.clock(0)
    assert ros.spin_until(lambda: len(peer.got) >= n)
    block = ProfileRunway(profile, speed, DT, wheelbase).generate(n)
    np.testing.assert_array_equal(np.array([e for _, e, _ in peer.got]), block.elevation_m)
    np.testing.assert_array_equal(np.array([r for _, _, r in peer.got]), block.rate_m_per_s)
    assert np.abs(block.elevation_m).max() > 0.01  # the bump is under the nose in the run


@pytest.mark.parametrize('content, needle', [
    (None, 'cannot read runway profile'),
    ('distance_m,elevation_m\n0.0,0.0\n0.1,0.0\n', 'too short'),
    ('distance_m,height\n0,0\n1,0\n', 'elevation_m'),
])
def test_a_bad_profile_is_a_parameter_error_naming_profile_csv(ros, tmp_path, content, needle):
    path = tmp_path / 'profile.csv'
    if content is not None:
        path.write_text(content)
    with pytest.raises(ParameterError) as info:
        ros.build(RunwayNode, profile_csv=str(path), duration_s=1.0)
    assert info.value.field == 'profile_csv' and needle in str(info.value)


def test_bytes_that_are_no_clock_are_dropped_and_counted(ros):
    node = ros.build(CountingRunway, **{'runway.seed': 11, 'lookahead_steps': 5,
                                        'duration_s': 0.012, 'dt_s': DT})
    peer = ClockPeer(ros, node)
    peer.pub.publish(b'\x00\x01\x00\x00\x07')  # 5 raw bytes on /clock: no Clock (12)
    peer.clock(0)
    assert ros.spin_until(lambda: node.clocks == 2 and len(peer.got) >= 5)
    assert node.unreadable == 1
    check_against_offline(peer.got, node.cfg.runway)  # the good clock released step 0's
