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

"""Tests of gear_hil.bag.framing: every Message record reaches its channel's consumer, in order."""

from gear_hil.bag.definitions import message_definition
from gear_hil.bag.framing import Framer, gather
from gear_hil.bag.writer import McapWriter
from gear_hil.base.errors import RecordingFormatError
from gear_hil.contract import messages as itf
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap.writer import IndexType, Writer
import numpy as np
import pytest
from rclpy.serialization import serialize_message


class _Log:
    """A consumer: the (channel, log time) of every record it is given."""

    def __init__(self):
        self.capacity = None
        self.got = []

    def add(self, buf, starts, limit, log, key, channel):
        """Keep the channels and log times of the records."""
        assert np.all(starts < limit)
        self.got += list(zip(channel.tolist(), log.tolist()))


class _Frame(Framer):
    """Every channel to one consumer."""

    def __init__(self, path, **kwargs):
        super().__init__(path, True, kwargs.pop('block_bytes', 1 << 20), None, True)
        self.log = _Log()

    def consumer(self, channel, schema):
        """Return the one consumer."""
        return self.log


def _expected(path):
    """(channel, log time) of every message, in file order, as the mcap library reads them."""
    with open(path, 'rb') as f:
        return [(r.channel_id, r.log_time) for r in StreamReader(f).records
                if isinstance(r, Message)]


def _write(path, **kwargs):
    with open(path, 'wb') as stream:
        w = Writer(stream, **kwargs)
        w.start(profile='ros2')
        type_name = itf.TOPICS[itf.CLOCK]
        sid = w.register_schema(type_name, 'ros2msg',
                                message_definition(type_name).encode('utf-8'))
        ids = [w.register_channel(itf.CLOCK, 'cdr', sid) for _ in range(2)]
        for k in range(500):
            w.add_message(ids[k % 2], k, serialize_message(itf.clock_msg(k)), k)
        w.finish()


@pytest.mark.parametrize('kwargs', [{}, {'chunk_size': 1000}, {'use_chunking': False},
                                    {'index_types': IndexType.NONE}])
def test_every_message_reaches_its_consumer_in_file_order(tmp_path, kwargs):
    path = tmp_path / 'run.mcap'
    _write(path, **kwargs)
    frame = _Frame(path)
    assert frame.frame()  # finished
    assert frame.log.got == _expected(path)
    assert frame.profile == 'ros2' and len(frame.log.got) == 500


def test_a_cut_file_frames_up_to_its_last_whole_chunk(tmp_path):
    path = tmp_path / 'run.mcap'
    with McapWriter(path, chunk_size=2048) as w:
        w.add_channel(itf.CLOCK, itf.TOPICS[itf.CLOCK])
        for k in range(2000):
            w.write(itf.CLOCK, serialize_message(itf.clock_msg(k)), k)
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(path.read_bytes()[:path.stat().st_size // 2])
    frame = _Frame(cut, block_bytes=1)
    assert not frame.frame()
    with open(path, 'rb') as f:
        whole = [(m.channel_id, m.log_time) for _, _, m in make_reader(f).iter_messages()]
    assert 0 < len(frame.log.got) < 2000 and frame.log.got == whole[:len(frame.log.got)]


def test_not_mcap_is_refused(tmp_path):
    path = tmp_path / 'x.mcap'
    path.write_bytes(b'hello')
    with pytest.raises(RecordingFormatError, match='not an MCAP file'):
        _Frame(path).frame()


def test_gather_copies_items_at_byte_offsets():
    buf = np.frombuffer(bytes(range(20)), np.uint8)
    got = gather(buf, np.array([0, 3, 12]), np.dtype('<u4'))
    assert got.tolist() == [int.from_bytes(bytes(range(o, o + 4)), 'little') for o in (0, 3, 12)]
