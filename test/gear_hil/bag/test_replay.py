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

"""Tests of gear_hil.bag.replay: the pure schedule of ``gear-hil replay``."""

from gear_hil.bag.replay import build_schedule, check_speed, Schedule, select_topics
from gear_hil.base.errors import GearHilError, ReplayError
import numpy as np
import pytest


def _two_topics():
    times = {'/a': np.array([0, 2_000_000, 4_000_000]), '/b': np.array([1_000_000, 4_000_000])}
    data = {'/a': [b'a0', b'a1', b'a2'], '/b': [b'b0', b'b1']}
    types = {'/a': 'sensor_msgs/msg/JointState', '/b': 'rosgraph_msgs/msg/Clock'}
    return times, data, types


def test_messages_are_merged_by_log_time_with_their_original_spacing():
    times, data, types = _two_topics()
    s = build_schedule(times, data, types, ['/a', '/b'])
    assert s.data == (b'a0', b'b0', b'a1', b'a2', b'b1')  # tie at 4 ms: topic order
    assert s.topics == ('/a', '/b', '/a', '/a', '/b')
    np.testing.assert_allclose(s.offsets_s, [0.0, 0.001, 0.002, 0.004, 0.004])
    assert s.duration_s == pytest.approx(0.004)
    assert s.counts() == {'/a': 3, '/b': 2}
    assert s.types == types


def test_speed_scales_the_offsets_and_the_start_is_the_first_message():
    times, data, types = _two_topics()
    s = build_schedule({'/b': times['/b']}, data, types, ['/b'], speed=2.0)
    np.testing.assert_allclose(s.offsets_s, [0.0, 0.0015])
    for bad in (0.0, -1.0, float('nan'), float('inf')):
        with pytest.raises(ReplayError, match='--speed'):
            check_speed(bad)


def test_due_returns_the_messages_whose_time_has_come():
    times, data, types = _two_topics()
    s = build_schedule(times, data, types, ['/a', '/b'])
    assert s.due(0, -1.0) == 0
    assert s.due(0, 0.0) == 1
    assert s.due(1, 0.0025) == 3
    assert s.due(3, 0.004) == 5
    assert s.due(4, 0.0) == 4  # never goes back


def test_unknown_topic_is_named_with_the_topics_of_the_file():
    with pytest.raises(ReplayError) as info:
        select_topics({'/clock': 3, '/gear/nose/strut': 3}, ['/gear/nose/strut', '/nope'])
    msg = str(info.value)
    assert 'unknown topic /nope' in msg and '/clock, /gear/nose/strut' in msg
    assert isinstance(info.value, GearHilError)


def test_default_topics_are_those_with_messages_and_empty_is_an_error():
    assert select_topics({'/a': 2, '/b': 0, '/c': 1}, None) == ('/a', '/c')
    assert select_topics({'/a': 2, '/c': 1}, ['/c', '/c', '/a']) == ('/c', '/a')
    with pytest.raises(ReplayError, match='no messages'):
        select_topics({'/a': 0}, None)
    with pytest.raises(ReplayError, match='no messages'):
        select_topics({'/a': 0, '/b': 1}, ['/a'])


def test_schedule_shape_is_checked():
    with pytest.raises(ValueError, match='one entry per message'):
        Schedule(('/a',), np.zeros(2), (b'',), {})
    with pytest.raises(ValueError, match='non-decreasing'):
        Schedule(('/a', '/a'), np.array([1.0, 0.0]), (b'', b''), {})
    with pytest.raises(ValueError, match='log times'):
        build_schedule({'/a': np.array([0, 1])}, {'/a': [b'x']}, {'/a': 'x/msg/Y'}, ['/a'])
