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


"""docs/controllers.md runs as written: its user law and its Python example."""

import json
from pathlib import Path
import re

from gear_hil.cli.main import main
import numpy as np
import pytest

DOC = Path(__file__).resolve().parents[1] / 'docs' / 'controllers.md'


def _python_blocks():
    return re.findall(r'```python\n(.*?)```', DOC.read_text(encoding='utf-8'), re.S)


@pytest.fixture
def soft_strut(users_law, monkeypatch):
    """Return the doc's user law, written to soft_strut.py on the Python path."""
    monkeypatch.syspath_prepend(str(users_law))
    return (users_law / 'soft_strut.py').read_text(encoding='utf-8')


def _bounce(capsys, *argv):
    assert main(['simulate', '--duration', '6', '--settle', '1', '--seed', '1', '--json',
                 '--quiet', *argv]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_users_law_of_the_doc_loads_runs_and_softens_the_ride(soft_strut, capsys, tmp_path):
    assert len(soft_strut.strip().splitlines()) <= 32  # "a complete law" stays short
    passive = _bounce(capsys, '--mode', 'passive')['rms']['bounce_accel']
    doc = _bounce(capsys, '--mode', 'active', '--controller', 'soft_strut:SoftStrut')
    assert doc['config']['law'] == 'soft_strut:SoftStrut'
    assert doc['config']['law_params']['nose']['cancel_n_s_per_m'] == 1.0e5
    assert doc['config']['law_params']['left_main']['cancel_n_s_per_m'] == 4.0e5
    assert doc['rms']['bounce_accel'] < 0.9 * passive
    f = tmp_path / 'soft.yaml'
    f.write_text('all_gears:\n  cancel_n_s_per_m: 3.0e+5\n')
    doc = _bounce(capsys, '--mode', 'active', '--controller', 'soft_strut:SoftStrut',
                  '--controller-params', str(f))
    assert [g['cancel_n_s_per_m'] for g in doc['config']['law_params'].values()] == [3.0e5] * 3


def test_the_python_example_of_the_doc_runs():
    example = _python_blocks()[1]
    scope = {}
    exec(compile(example, str(DOC), 'exec'), scope)  # noqa: S102 - our own documentation
    rms = scope['rms']
    assert scope['law'].params.nose.damping_fraction == 0.7
    assert np.asarray(rms['bounce_accel']).shape == (10,)


def test_a_users_law_without_a_linearisation_is_reported_unchecked(soft_strut, capsys):
    doc = _bounce(capsys, '--mode', 'active', '--controller', 'soft_strut:SoftStrut')
    assert doc['stability'] == {
        'checked': False, 'law': 'soft_strut:SoftStrut',
        'reason': 'linearised loop (soft_strut:SoftStrut): not checked, the law has no '
                  'linear_state_space()'}
