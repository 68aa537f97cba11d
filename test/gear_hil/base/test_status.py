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

"""Tests of gear_hil.base.status: diagnostic_updater's names and frequency keys."""

from gear_hil.base.status import frequency_values, node_of, status_name, task_of


def test_names_are_node_colon_task():
    name = status_name('pid_nose', 'safety')
    assert name == 'pid_nose: safety'
    assert (node_of(name), task_of(name)) == ('pid_nose', 'safety')
    assert (node_of('plain'), task_of('plain')) == ('plain', '')


def test_frequency_values_have_diagnostic_updaters_keys_and_formats():
    assert frequency_values(500, 2500, 1.0, 500.0) == {
        'Events in window': '500', 'Events since startup': '2500',
        'Duration of window (s)': '1.000000', 'Actual frequency (Hz)': '500.000000',
        'Target frequency (Hz)': '500.000000'}
    assert frequency_values(0, 0, 0.0)['Actual frequency (Hz)'] == '0.000000'
    assert 'Target frequency (Hz)' not in frequency_values(1, 1, 1.0)
