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

"""Tests of gear_hil.bag.mcapfile: the footer, and the records of finished and cut files."""

import mmap

from gear_hil.bag.mcapfile import has_footer, MAGIC, one_line, OP_LEN, records
from gear_hil.bag.writer import McapWriter
from gear_hil.base.errors import RecordingFormatError
from gear_hil.contract import messages as itf
from mcap.records import Footer, Header, Message
import pytest
from rclpy.serialization import serialize_message


@pytest.fixture
def finished(tmp_path):
    """Return a finished recording of 2000 /clock messages in small chunks."""
    path = tmp_path / 'run.mcap'
    with McapWriter(path, chunk_size=2048) as w:
        w.add_channel(itf.CLOCK, itf.TOPICS[itf.CLOCK])
        for k in range(2000):
            w.write(itf.CLOCK, serialize_message(itf.clock_msg(k * 1_000_000)), k * 1_000_000)
    return path


def test_a_finished_file_has_its_footer_a_cut_one_not(finished, tmp_path):
    data = finished.read_bytes()
    assert data[:len(MAGIC)] == MAGIC
    with open(finished, 'rb') as f:
        assert has_footer(f, len(data))
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:  # what columnar passes
            assert has_footer(mm, len(data))
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:-1])
    with open(cut, 'rb') as f:
        assert not has_footer(f, len(data) - 1)
    assert OP_LEN.unpack(data[len(MAGIC):len(MAGIC) + 9])[0] == 0x01  # the header


def test_records_of_a_cut_file_end_at_its_last_whole_record(finished, tmp_path):
    whole = list(records(finished))
    assert isinstance(whole[0], Header) and isinstance(whole[-1], Footer)
    n = sum(isinstance(r, Message) for r in whole)
    assert n == 2000
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(finished.read_bytes()[:finished.stat().st_size // 2])
    opened = []
    part = [r for r in records(cut, opened.append) if isinstance(r, Message)]
    assert 0 < len(part) < n and [m.log_time for m in part] == [
        m.log_time for m in whole if isinstance(m, Message)][:len(part)]
    assert len(opened) == 1 and opened[0].closed


def test_not_mcap_and_one_line_errors(tmp_path):
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not mcap')
    with pytest.raises(RecordingFormatError, match='not an MCAP file'):
        list(records(junk))
    assert one_line(ValueError('a\n  b')) == 'ValueError: a b'
    assert one_line(KeyError()) == 'KeyError'
