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

"""Tests of ``gear-hil demo`` (gear_hil.cli.demo): passive and active beside the paper."""


def test_demo(cli):
    code, out, _ = cli('demo', '--duration', '2', '--settle', '1')
    assert code == 0
    assert 'passive' in out and 'reduction' in out and '0.8551' in out
    code, out, _ = cli('demo', '--duration', '2', '--settle', '1', '--seeds', '3')
    assert code == 0 and 'seeds 0..2 (mean +/- sd)' in out and '+/-' in out


def test_demo_with_a_law_names_it_and_reduces_bounce(cli):
    code, out, _ = cli('demo', '--duration', '4', '--settle', '1', '--seeds', '2', '--quiet',
                       '--controller', 'compensated-skyhook')
    assert code == 0
    assert 'passive and active (compensated-skyhook) on the same runway' in out
    bounce = next(line for line in out.splitlines() if 'bounce acceleration' in line)
    reduction = float(bounce.split()[8])  # label (2 words), passive, active, reduction
    assert reduction > 10.0, bounce


def test_demo_refuses_a_bad_law(one_line_error):
    one_line_error(['demo', '--duration', '2', '--settle', '1', '--controller', 'nope'],
                   "unknown controller 'nope'")
