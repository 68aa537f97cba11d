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
from gear_hil.cli.main import main

N = 3000  # the steps of the recorder_like fixture (test/gear_hil/conftest.py)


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
