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

"""Tests of gear_hil.nodes.imu_pairing: strut and IMU samples paired by exact stamp."""

import math
import random

from gear_hil.nodes.imu_pairing import ImuFeed, ImuPairing, KEEP


def _nan(x):
    return isinstance(x, float) and math.isnan(x)


def test_either_order_pairs_the_same_stamp():
    p = ImuPairing()
    assert p.add_strut(0, 's0') == []
    assert p.add_imu(0, 1.5) == [(0, 's0', 1.5)]
    assert p.add_imu(1, 2.5) == []
    assert p.add_strut(1, 's1') == [(1, 's1', 2.5)]
    assert p.lost == 0


def test_any_interleaving_of_a_lockstep_run_gives_every_step_its_own_imu_sample():
    rng = random.Random(4)
    for _ in range(200):
        p, got = ImuPairing(), []
        for k in range(20):  # lockstep: step k + 1 is sent once step k is answered
            events = [('s', k), ('i', k)]
            rng.shuffle(events)
            for kind, t in events:
                got += p.add_strut(t, f's{t}') if kind == 's' else p.add_imu(t, float(t))
        assert got == [(k, f's{k}', float(k)) for k in range(20)] and p.lost == 0


def test_a_lost_imu_sample_answers_its_strut_sample_with_nan_on_the_next_sample():
    p = ImuPairing()
    p.add_strut(0, 's0')
    (t, v, a), = p.add_strut(1, 's1')  # IMU of 0 never came
    assert (t, v) == (0, 's0') and _nan(a) and p.lost == 1
    assert p.add_imu(1, 3.0) == [(1, 's1', 3.0)]
    p.add_strut(2, 's2')
    (t, v, a), = p.add_imu(3, 4.0)  # the next IMU sample shows it too
    assert (t, v) == (2, 's2') and _nan(a)
    assert p.add_strut(3, 's3') == [(3, 's3', 4.0)]


def test_a_lost_strut_sample_drops_its_imu_sample_and_a_duplicate_waits_once():
    p = ImuPairing()
    p.add_imu(0, 1.0)
    p.add_imu(1, 2.0)
    assert p.add_strut(1, 's1') == [(1, 's1', 2.0)]
    # The IMU sample of 0 went when strut sample 1 came: a late strut sample 0 waits, and
    # the next IMU sample answers it without one.
    assert p.add_strut(0, 's0') == []
    (t, v, a), = p.add_imu(2, 3.0)
    assert (t, v) == (0, 's0') and _nan(a)
    p = ImuPairing()
    assert p.add_strut(5, 'a') == [] and p.add_strut(5, 'a') == []
    assert p.add_imu(5, 1.0) == [(5, 'a', 1.0)]


def test_without_an_imu_publisher_a_strut_sample_is_answered_at_once_with_nan():
    p = ImuPairing()
    (t, v, a), = p.add_strut(0, 's0', imu_published=False)
    assert (t, v) == (0, 's0') and _nan(a) and p.lost == 1


def test_imu_samples_waiting_for_their_strut_samples_are_bounded():
    p = ImuPairing()
    for k in range(3 * KEEP):
        p.add_imu(k, float(k))
    assert len(p._imu) == KEEP and min(p._imu) == 2 * KEEP


def test_a_duplicate_strut_sample_after_pairing_is_dropped_not_lost():
    p = ImuPairing()
    p.add_imu(0, 1.0)
    assert p.add_strut(0, 's0') == [(0, 's0', 1.0)]
    assert p.add_strut(0, 's0') == [] and p.lost == 0
    assert p.add_imu(1, 2.0) == [] and p.add_strut(1, 's1') == [(1, 's1', 2.0)]


def test_a_restarted_timeline_never_pairs_an_imu_sample_of_the_old_run():
    p = ImuPairing()
    for k in range(4):
        p.add_imu(k, float(k))
        p.add_strut(k, f's{k}')
    p.add_imu(5, 99.0)  # the old run's IMU of 5; its strut sample never came
    # The plant restarts at 0: the strut sample of 0 comes first, then its IMU sample.
    assert p.add_strut(0, 'n0') == []
    assert p.add_imu(0, 10.0) == [(0, 'n0', 10.0)]
    for k in range(1, 6):
        if k == 5:  # the strut first: the old run's 99.0 must not answer it
            assert p.add_strut(k, f'n{k}') == []
            assert p.add_imu(k, 10.0 + k) == [(k, f'n{k}', 15.0)]
        else:
            p.add_imu(k, 10.0 + k)
            assert p.add_strut(k, f'n{k}') == [(k, f'n{k}', 10.0 + k)]
    assert p.lost == 0


class _Status:
    def __init__(self, n):
        self.current_count = n


def test_the_feed_waits_in_lockstep_answers_in_real_time_and_says_why_once():
    from gear_hil.contract.errors import BadSample

    said = []

    def decode(data):
        if data == b'frame':
            raise BadSample('wrong frame', 7)
        if data == b'junk':
            raise BadSample('not an Imu')
        return int(data), (0.5,)

    lock = ImuFeed('/gear/nose/imu', decode, False, said.append, 'skyhook')
    assert lock.add_strut(0, 's0') == [] and len(said) == 1  # waits, says why
    assert 'nothing publishes /gear/nose/imu' in said[0] and "'skyhook'" in said[0]
    assert lock.add_imu(b'0') == [(0, 's0', 0.5)]
    lock.add_strut(1, 's1')
    assert len(said) == 1  # once
    rt = ImuFeed('/gear/nose/imu', decode, True, said.append, 'skyhook')
    (t, v, a), = rt.add_strut(0, 's0')  # real time, no publisher: at once, without
    assert (t, v) == (0, 's0') and math.isnan(a)
    rt.matched(_Status(1))
    assert rt.add_strut(7, 's7') == [] and rt.publishers == 1
    (t, v, a), = rt.add_imu(b'frame')  # another frame: its strut sample gets NaN
    assert (t, v) == (7, 's7') and math.isnan(a)
    assert rt.add_imu(b'junk') == [] and rt.unreadable == 1


def test_the_feed_refuses_once_strut_samples_have_come_without_an_imu_publisher():
    feed = ImuFeed('/gear/nose/imu', None, True, lambda line: None, 'skyhook')
    s = 1_000_000_000
    feed.strut_matched(_Status(1))                        # a publisher (fault_node, say)...
    assert feed.refusal(100 * s, 2.0) is None             # ...but no sample yet: no verdict
    feed.add_strut(0, 's0', 10 * s)                       # the first sample starts the wait
    feed.add_strut(1, 's1', 11 * s)
    assert feed.refusal(11 * s, 2.0) is None              # within the wait
    why = feed.refusal(12 * s, 2.0)
    assert "'skyhook' needs the airframe IMU" in why and 'nothing publishes /gear/nose/imu' in why
    assert 'for 2 s' in why and 'publish_imu:=true' in why
    feed.strut_matched(_Status(0))                        # the bridge went away: wait again
    assert feed.refusal(20 * s, 2.0) is None
    feed.add_strut(5, 's5', 30 * s)
    assert feed.refusal(31 * s, 2.0) is None and feed.refusal(32 * s, 2.0) is not None
    feed.matched(_Status(1))                              # an IMU publisher: it may run
    assert feed.refusal(40 * s, 2.0) is None and feed.imu_seen
    # An IMU lost later (a driver restarting, the plant's exit seen on the IMU topic first)
    # is a fault of the run, answered with the safe position: never a refusal.
    feed.matched(_Status(0))
    feed.add_strut(9, 's9', 60 * s)
    assert feed.refusal(80 * s, 2.0) is None
