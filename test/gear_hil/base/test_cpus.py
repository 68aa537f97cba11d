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

"""CPU lists and the run's CPU layout."""

import array

from gear_hil.base.cpus import cpu_list_text, format_cpu_list, layout, LOOP_NODES, parse_cpu_list
from hypothesis import given, settings, strategies as st
import pytest


@pytest.mark.parametrize('text, cpus', [
    ('', set()), ('  ', set()), ('0', {0}), ('3', {3}), ('0-2', {0, 1, 2}),
    ('0-2,5', {0, 1, 2, 5}),
    ('5,0-1', {0, 1, 5}), (' 1 , 3 ', {1, 3}), ('2-2', {2}), ('0,0', {0}),
])
def test_a_cpu_list_reads_as_linux_writes_it(text, cpus):
    assert parse_cpu_list(text) == frozenset(cpus)


@pytest.mark.parametrize('text, says', [
    ('a', "'a' is not a CPU number or range"),
    ('1-', "'1-' is not a CPU number or range"),
    ('-1', "'-1' is not a CPU number or range"),
    ('0,,1', "'' is not a CPU number or range"),
    ('1.5', "'1.5' is not a CPU number or range"),
    ('\uff19', 'is not a CPU number or range'),  # a full-width digit is not a CPU number
    ('2-1', "range '2-1' goes down"),
    ('4096', 'CPU 4096 is above 4095'),
    (3, 'expected a CPU list'),
])
def test_a_bad_cpu_list_names_the_bad_part(text, says):
    with pytest.raises(ValueError) as err:
        parse_cpu_list(text)
    assert says in str(err.value)


def test_a_cpu_set_is_written_with_ranges_folded():
    assert format_cpu_list([]) == ''
    assert format_cpu_list({5, 0, 1, 2, 7, 8}) == '0-2,5,7-8'
    assert format_cpu_list([4, 4]) == '4'


@settings(max_examples=200, derandomize=True, deadline=None)
@given(st.sets(st.integers(0, 64), max_size=20))
def test_writing_then_reading_a_cpu_set_gives_it_back(cpus):
    assert parse_cpu_list(format_cpu_list(cpus)) == frozenset(cpus)


def test_split_gives_the_loop_one_cpu_and_the_rest_the_others():
    assert LOOP_NODES == ('plant_node', 'pid_nose', 'pid_left_main', 'pid_right_main',
                          'central_controller')
    assert layout({0, 1}, 'split') == {'loop': '0', 'other': '1'}
    assert layout([6, 2, 3, 4], 'split') == {'loop': '2', 'other': '3-4,6'}
    assert layout({1}, 'split') == {}  # one CPU: nothing to split
    assert layout({0, 1, 2}, 'none') == {}
    with pytest.raises(ValueError, match=r"unknown CPU layout 'spread' \(expected one of: "
                                         r'none, split\)'):
        layout({0, 1}, 'spread')


@pytest.mark.parametrize('value, text', [
    (1, '1'), (0, '0'), ([0, 1], '0,1'), ((3, 0), '3,0'), (array.array('q', [2, 3]), '2,3'),
    (-1, '-1'), ([0, -1], '0,-1'), ('0-1', '0-1'),
    (True, True), ([], []), ([0, 'a'], [0, 'a']), ([True], [True]), (1.0, 1.0),
])
def test_a_cpu_number_or_a_list_of_them_reads_as_a_cpu_list(value, text):
    # What YAML and ``-p`` give for cpu_affinity: 1 and [0, 1]; the rest is left for the
    # parameter's type check to refuse.
    assert cpu_list_text(value) == text


def test_a_negative_cpu_is_named_by_the_parameter_check():
    from gear_hil.base.errors import ParameterError
    from gear_hil.base.params import from_mapping
    from gear_hil.contract.node_params import PidNodeParams

    assert from_mapping(PidNodeParams, {'cpu_affinity': [1, 0]}).cpu_affinity == '1,0'
    assert from_mapping(PidNodeParams, {'cpu_affinity': 1}).cpu_affinity == '1'
    with pytest.raises(ParameterError, match="cpu_affinity: '-1' is not a CPU number"):
        from_mapping(PidNodeParams, {'cpu_affinity': [0, -1]})
    with pytest.raises(ParameterError, match='cpu_affinity: expected a string, got 2.5'):
        from_mapping(PidNodeParams, {'cpu_affinity': 2.5})
