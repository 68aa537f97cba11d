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

"""Tests of ``gear-hil recover`` (gear_hil.cli.recover): the command and its bad input."""

from gear_hil.bag.reader import read_run
from gear_hil.bag.writer import McapWriter
from gear_hil.cli.main import main
from gear_hil.contract import messages as itf, topics
from mcap.reader import make_reader
import pytest
from rclpy.serialization import serialize_message

N = 3000


def _recording(path, finish=True):
    """A recording like the recorder's: metadata first, then /clock and a strut per step."""
    w = McapWriter(path, chunk_size=4096, metadata={'gear_hil': {'config': '{"dt_s": 0.001}'}})
    w.add_channel(topics.CLOCK, topics.TOPICS[topics.CLOCK], metadata={'offered_qos_profiles':
                                                                          '- depth: 1000'})
    strut = topics.strut_topic('nose')
    w.add_channel(strut, topics.TOPICS[strut])
    for k in range(N):
        t = k * 1_000_000
        w.write(topics.CLOCK, serialize_message(itf.clock_msg(t)), t)
        w.write(strut, serialize_message(itf.strut_msg('nose', t, 0.01 * k, 0.0, 1.0)), t)
    if finish:
        w.finish()
    return w


@pytest.fixture
def killed(tmp_path):
    """The file a SIGKILLed recorder leaves: no summary, no footer, a torn last chunk."""
    whole = tmp_path / 'whole.mcap'
    _recording(whole)
    data = whole.read_bytes()
    with open(whole, 'rb') as f:
        assert make_reader(f).get_summary() is not None  # the whole file is finished
    cut = tmp_path / 'killed.mcap'
    # Cut in the middle of the data section: the last chunk is torn, the summary gone.
    cut.write_bytes(data[:int(len(data) * 0.6)])
    return cut


def test_cli_recover_then_analyze(tmp_path, killed, capsys):
    out = tmp_path / 'fixed.mcap'
    assert main(['recover', str(killed), str(out), '--quiet']) == 0
    text, err = capsys.readouterr()
    assert text.startswith('recovered ') and 'had no footer' in text and str(out) in text
    assert read_run(out).finished


def test_bad_input_exits_2_and_nothing_is_overwritten(tmp_path, killed, one_line_error):
    taken = tmp_path / 'taken.mcap'
    taken.write_bytes(b'precious')
    one_line_error(['recover', killed, taken], 'never overwritten')
    assert taken.read_bytes() == b'precious'
    one_line_error(['recover', tmp_path / 'missing.mcap', tmp_path / 'o.mcap'],
                   'no such file')
    notes = tmp_path / 'notes.mcap'
    notes.write_text('not a recording\n')
    one_line_error(['recover', notes, tmp_path / 'o.mcap'], 'not an MCAP file')
    one_line_error(['recover', killed, tmp_path / 'nodir' / 'o.mcap'],
                   'does not exist')
    # A file damaged before its tail (a flipped byte inside a chunk) is refused, not copied.
    bad = tmp_path / 'bad.mcap'
    data = bytearray(killed.read_bytes())
    data[len(data) // 3] ^= 0xFF
    bad.write_bytes(bytes(data))
    one_line_error(['recover', bad, tmp_path / 'o.mcap'], 'corrupt')
    assert not (tmp_path / 'o.mcap').exists()
    one_line_error(['recover', killed], 'OUT.mcap')
