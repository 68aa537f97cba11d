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

"""The kit's JSON document and text table (gear_hil.stack.conformance_run).

The end-to-end runs of the kit are in test/gear_hil/cli/test_conformance.py.
"""

import json
from pathlib import Path

from gear_hil.contract.conformance_plan import Plan
from gear_hil.stack.conformance import Check, Collected, Report
from gear_hil.stack.conformance_run import document, KitOutcome, text


def _outcome(tmp_path: Path) -> KitOutcome:
    report = Report((Check('types', True, 'all', 'contract'),
                     Check('rate', False, '42 Hz', '>= 90 Hz')))
    collected = Collected(plan=Plan(rate_hz=100.0, duration_s=6.0, gear='left_main'),
                          series={}, publishers={}, notes=('the plant ended early',))
    return KitOutcome(report, collected, {'plant': 0, 'pid_nose': 0}, tmp_path)


def test_the_document_says_what_passed_failed_and_ran(tmp_path):
    doc = document(_outcome(tmp_path), 'ros2 run my_rig bridge')
    assert doc['passed'] is False and doc['failed'] == ['rate']
    assert [c['name'] for c in doc['checks']] == ['types', 'rate']
    assert doc['plant'] == 'ros2 run my_rig bridge' and doc['logs'] == str(tmp_path)
    assert doc['plan']['rate_hz'] == 100.0 and doc['plan']['gear'] == 'left_main'
    assert doc['exit_codes'] == {'plant': 0, 'pid_nose': 0}
    assert doc['notes'] == ['the plant ended early']
    json.dumps(doc)  # JSON-ready


def test_the_text_has_the_header_the_table_and_the_notes(tmp_path):
    out = text(_outcome(tmp_path), 'bridge').splitlines()
    assert out[0] == 'gear-hil conformance: bridge'
    assert out[1].startswith('  100 Hz, 6 s of plant time, gear left_main stepped by ')
    assert out[1].endswith(f'; logs {tmp_path}')
    assert any('rate' in line and '42 Hz' in line for line in out)
    assert out[-1] == 'note: the plant ended early'


def test_a_controller_that_left_fails_the_run_though_every_check_passed(tmp_path):
    from dataclasses import replace

    ok = Report((Check('types', True, 'all', 'contract'),))
    outcome = replace(_outcome(tmp_path), report=ok)
    assert outcome.passed and document(outcome, 'bridge')['passed'] is True
    gone = replace(outcome, gone=('pid_nose',))
    assert not gone.passed and document(gone, 'bridge')['passed'] is False
    lines = text(gone, 'bridge').splitlines()
    assert 'FAIL: pid_nose exited by itself while the kit ran (see the notes)' in lines
    assert not any(line.startswith('FAIL') for line in text(outcome, 'bridge').splitlines())
