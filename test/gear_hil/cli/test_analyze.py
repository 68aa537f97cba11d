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

"""Tests of ``gear-hil analyze``: JSON like ``simulate --json``, CSV, markdown, bad input."""

import csv
import io
import json

from gear_hil.analysis.rows import ROWS
from gear_hil.bag.writer import McapWriter
from gear_hil.contract import messages as itf, topics
import pytest
from rclpy.serialization import serialize_message

SIM_ONLY = ('n_steps', 'settle_steps', 'runway_source')  # derived, not in the recording


def _get(table, key):
    for part in key.split('.'):
        table = table[part]
    return table


def test_json_has_simulates_keys_and_values(cli, simulated):
    path, sim = simulated
    code, out, err = cli('analyze', path, '--json')
    assert code == 0 and err == ''
    doc = json.loads(out)
    assert set(sim) - {'stability'} <= set(doc)  # the model's loop check: simulate only
    assert set(doc) == {'rms', 'units', 'config', 'peak', 'crest', 'psd_peak_hz', 'iso2631',
                        'controller_state', 'analysis'}
    assert doc['units'] == sim['units']
    assert set(doc['rms']) == set(sim['rms'])
    for key, value in doc['rms'].items():
        if isinstance(value, dict):
            assert set(value) == set(sim['rms'][key])
    for key, _, _ in ROWS:
        assert _get(doc['rms'], key) == pytest.approx(_get(sim['rms'], key), rel=1e-9), key
    # active_force: one sample fewer (the last step's force is in no message)
    for g, value in doc['rms']['active_force'].items():
        assert value == pytest.approx(sim['rms']['active_force'][g], rel=2e-3)
    assert doc['config'] == {k: v for k, v in sim['config'].items() if k not in SIM_ONLY}
    assert doc['analysis']['settle_s'] == 0.5  # the run's own settle_s
    assert doc['analysis']['samples'] == 1000 and doc['analysis']['sample_rate_hz'] == 1000.0
    assert doc['analysis']['finished'] is True
    for key in ('peak', 'crest', 'psd_peak_hz'):
        assert set(doc[key]) == set(doc['rms'])
    assert doc['peak']['bounce_accel'] >= doc['rms']['bounce_accel']
    assert doc['crest']['bounce_accel'] == pytest.approx(
        doc['peak']['bounce_accel'] / doc['rms']['bounce_accel'])
    iso = doc['iso2631']
    assert {k: v['weighting'] for k, v in iso.items()} == {
        'bounce_accel': 'Wk', 'pitch_accel': 'We', 'roll_accel': 'We'}
    assert iso['bounce_accel']['units']['vdv'] == 'm/s^1.75'
    assert 0 < iso['bounce_accel']['rms'] < doc['rms']['bounce_accel']
    # Each gear's controller state (contract v1.2): RMS of each PID term, its units, shares.
    state = doc['controller_state']
    assert set(state) == set(doc['rms']['strut_travel'])
    for g, gear_state in state.items():
        assert gear_state['samples'] == 1000
        assert gear_state['rms']['error_m'] == pytest.approx(doc['rms']['strut_travel'][g],
                                                             rel=1e-12)  # e = -s
        assert gear_state['units']['p_term_m'] == 'm' and gear_state['units']['saturated'] == '1'
        assert 0.0 <= gear_state['saturated_share'] <= 1.0
        assert gear_state['safe_position_share'] == 0.0


def test_no_controller_state_leaves_it_out(cli, simulated):
    path, _ = simulated
    code, out, _ = cli('analyze', path, '--json', '--no-controller-state')
    assert code == 0 and json.loads(out)['controller_state'] == {}


def test_settle_flag_changes_the_window(cli, simulated):
    path, _ = simulated
    _, out, _ = cli('analyze', path, '--json', '--settle', '0')
    doc = json.loads(out)
    assert doc['analysis']['settle_s'] == 0.0 and doc['analysis']['samples'] == 1500


def test_csv_and_markdown_have_one_row_per_response(cli, simulated):
    path, _ = simulated
    _, out, _ = cli('analyze', path, '--json')
    doc = json.loads(out)
    code, out, _ = cli('analyze', path, '--csv')
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    keys = [k for k, _, _ in ROWS] + [f'active_force.{g}' for g in topics.GEARS]
    assert [r['response'] for r in rows] == keys
    for r in rows:
        assert float(r['rms']) == pytest.approx(_get(doc['rms'], r['response']), rel=1e-5)
    assert rows[0]['iso_weighting'] == 'Wk' and rows[3]['iso_weighting'] == ''
    code, out, _ = cli('analyze', path, '--markdown')
    table = [ln for ln in out.splitlines() if ln.startswith('|')]
    assert code == 0 and len(table) == 2 + len(keys)
    assert table[0].startswith('| response | unit | rms |')
    code, out, _ = cli('analyze', path)
    assert code == 0 and 'ISO 2631-1' in out and 'strut_travel.left_main' in out


def test_output_formats_exclude_each_other(cli, simulated):
    code, _, err = cli('analyze', simulated[0], '--json', '--csv')
    assert code == 2 and err.count('\n') == 1 and 'not allowed with' in err


def test_bad_files_exit_2_with_one_line(cli, one_line_error, tmp_path, simulated):
    one_line_error(['analyze', tmp_path / 'missing.mcap'], 'no such file')
    text = tmp_path / 'notes.mcap'
    text.write_text('not a recording\n')
    one_line_error(['analyze', text], 'not an MCAP file')
    cut = tmp_path / 'cut.mcap'
    data = simulated[0].read_bytes()
    cut.write_bytes(data[:len(data) // 2])
    one_line_error(['analyze', cut], 'unfinished')
    one_line_error(['analyze', cut], f'gear-hil recover {cut} OUT.mcap')
    code, out, _ = cli('analyze', cut, '--partial', '--json')
    assert code == 0 and json.loads(out)['analysis']['finished'] is False
    clock_only = tmp_path / 'clock.mcap'
    with McapWriter(clock_only) as w:
        w.add_channel(topics.CLOCK, topics.TOPICS[topics.CLOCK])
        w.write(topics.CLOCK, serialize_message(itf.clock_msg(0)), 0)
    one_line_error(['analyze', clock_only], 'no messages on the contract topics')
    (tmp_path / 'dir').mkdir()
    one_line_error(['analyze', tmp_path / 'dir'], 'without metadata.yaml')


def test_bad_settle_exits_2(one_line_error, simulated):
    one_line_error(['analyze', simulated[0], '--settle', '-1'], '--settle')
    one_line_error(['analyze', simulated[0], '--settle', '9'], 'no sample at or after')
    one_line_error(['analyze', simulated[0], '--settle', 'x'], '--settle')
