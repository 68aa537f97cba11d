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

"""Tests of gear_hil.nodes.replay: publishing a schedule on the monotonic clock."""

import time


def test_play_publishes_each_message_no_earlier_than_its_offset():
    from gear_hil.bag.replay import build_schedule
    from gear_hil.nodes.replay import play

    times = {'/a': [0, 100_000_000, 300_000_000], '/b': [200_000_000]}
    data = {'/a': [b'0', b'1', b'3'], '/b': [b'2']}
    schedule = build_schedule(times, data, {'/a': 'x/msg/A', '/b': 'x/msg/B'}, ['/a', '/b'])
    sent = []

    class Pub:
        def publish(self, payload):
            sent.append((time.monotonic(), payload))

    start = time.monotonic()
    play(schedule, {'/a': Pub(), '/b': Pub()})
    assert [p for _, p in sent] == [b'0', b'1', b'2', b'3']
    for (t, _), offset in zip(sent, (0.0, 0.1, 0.2, 0.3)):
        assert t - start >= offset - 1e-3
