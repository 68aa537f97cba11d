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

"""Tests of gear_hil.bag.recover: a recording cut short becomes a complete, readable MCAP."""

from gear_hil.bag.reader import read_run
from gear_hil.bag.recover import recover
from mcap.reader import make_reader
import pytest

N = 3000  # the steps of the recorder_like fixture (test/gear_hil/conftest.py)


def test_a_killed_recording_is_recovered_up_to_its_last_whole_chunk(tmp_path, killed):
    before = read_run(killed)
    assert not before.finished and 0 < before.counts['/clock'] < N
    out = tmp_path / 'fixed.mcap'
    res = recover(killed, out)
    after = read_run(out)
    assert after.finished and not res.source_finished
    assert after.counts == before.counts == res.counts
    assert res.messages == sum(before.counts.values())
    for topic in before.topics:
        a, b = before[topic], after[topic]
        assert a.data == b.data and (a.log_time_ns == b.log_time_ns).all()
        assert a.definition == b.definition and a.type_name == b.type_name
        assert dict(a.channel_metadata) == dict(b.channel_metadata)
    assert after['/clock'].channel_metadata['offered_qos_profiles'] == '- depth: 1000'
    assert after.metadata['gear_hil'] == before.metadata['gear_hil']
    assert after.metadata['gear_hil.counts']['/clock'] == str(before.counts['/clock'])
    rec = after.metadata['gear_hil.recovered']
    assert rec['source'] == str(killed) and rec['source_finished'] == 'false'
    assert int(rec['last_log_time_ns']) == before['/clock'].log_time_ns[-1] == res.last_log_time_ns
    # The mcap library's own indexed reader (summary, chunk indexes) reads the result.
    with open(out, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_summary().statistics.message_count == res.messages
        assert sum(1 for _ in reader.iter_messages()) == res.messages


def test_a_finished_recording_keeps_its_counts_record(recorder_like, tmp_path):
    src = tmp_path / 'done.mcap'
    w = recorder_like(src, finish=False)
    w.add_metadata('gear_hil.counts', {'expected_steps': str(N), '/clock': str(N)})
    w.finish()
    res = recover(src, tmp_path / 'copy.mcap')
    after = read_run(tmp_path / 'copy.mcap')
    assert res.source_finished and res.messages == 2 * N
    assert after.metadata['gear_hil.counts']['expected_steps'] == str(N)


@pytest.mark.parametrize('finished', [True, False])
def test_progress_follows_the_source_read_position_up_to_the_end(tmp_path, killed, finished,
                                                                 monkeypatch):
    monkeypatch.setattr('gear_hil.bag.recover.PROGRESS_EVERY', 500)
    src = tmp_path / 'whole.mcap' if finished else killed
    calls = []
    recover(src, tmp_path / 'out.mcap', lambda done, total: calls.append((done, total)))
    total = src.stat().st_size
    assert len(calls) >= 2 and all(t == total for _, t in calls)
    done = [d for d, _ in calls]
    assert done == sorted(done) and done[-1] == total
    assert 0 < done[0] < total  # a read position of the source, not the bytes written
