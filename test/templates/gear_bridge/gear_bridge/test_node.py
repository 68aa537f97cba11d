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

"""The template's lifecycle node, its fake driver, passes ``gear-hil conformance`` at 500 Hz."""

import json
import os
from pathlib import Path
import sys

import pytest

ROOT = Path(__file__).resolve().parents[4]
BRIDGE = ROOT / 'templates' / 'gear_bridge'


@pytest.mark.ros
@pytest.mark.slow  # starts the six-process stack, in real time
@pytest.mark.realtime
def test_the_template_bridge_passes_the_kit_at_500_hz(gear_hil_cli, conformance_passed):
    # The bridge is started from the template's source tree, unconfigured; the kit drives
    # configure and activate through its change_state service (--lifecycle).
    plant = (f'env PYTHONPATH={BRIDGE}:{ROOT} {sys.executable} -m gear_bridge.node '
             '--ros-args -p driver:=fake -p dt_s:=0.002')
    proc = gear_hil_cli('conformance', '--plant', plant, '--lifecycle', 'gear_bridge',
                        '--rate', 500, '--json', '--quiet',
                        '--domain-id', os.environ['ROS_DOMAIN_ID'])
    doc = json.loads(proc.stdout)
    checks = {c['name']: c for c in doc['checks']}
    # Every check passes (or the kit says it was starved: only its timing checks may fail).
    assert proc.returncode == (0 if conformance_passed(doc) else 1), proc.stderr
    assert checks['diagnostics published']['measured'].endswith(
        'statuses from gear_bridge: step loop')
    assert 'gear_bridge: step loop: level 2 "left_main: stale valve command, safe position"' in \
        checks['command loss reported']['measured']
    log = (Path(doc['logs']) / 'conformance.log').read_text()
    assert 'lifecycle: gear_bridge: configure done' in log
    assert 'lifecycle: gear_bridge: activate done' in log
    assert doc['exit_codes']['plant'] == 0  # stopped by SIGINT: the safe position, then closed


@pytest.mark.ros
def test_no_driver_named_refuses_to_configure_and_deactivate_turns_the_drive_off(ros):
    from gear_bridge.node import BridgeNode
    from rclpy.lifecycle import TransitionCallbackReturn as Result

    bare = ros.build(BridgeNode)  # a params file whose section matched no node: no driver
    assert bare.trigger_configure() == Result.FAILURE and bare.driver is None
    node = ros.build(BridgeNode, driver='fake', dt_s=0.01, realtime_priority=0)
    assert node.status_name == 'gear_bridge: step loop' and node.hardware_id == 'fake rig'
    assert node.trigger_configure() == Result.SUCCESS
    assert node.trigger_activate() == Result.SUCCESS and node.driver.enabled
    k = node.core.k
    assert ros.spin_until(lambda: node.core.k > k + 2)  # it steps
    assert node.trigger_deactivate() == Result.SUCCESS
    assert not node.driver.enabled and node.driver.held_safe  # neutral, then the drive off
    assert node.trigger_activate() == Result.SUCCESS and node.driver.enabled
    assert node.trigger_deactivate() == Result.SUCCESS
    assert node.trigger_cleanup() == Result.SUCCESS and node.driver is None


def _doc(failed, notes):
    checks = [{'name': 'types', 'passed': True, 'measured': 'all'}]
    return {'checks': checks + [{'name': n, 'passed': False, 'measured': m}
                                for n, m in failed.items()],
            'notes': notes, 'exit_codes': {}}


def test_the_kit_forgives_only_its_own_lateness(conformance_passed):
    late = ["the loop ran up to 250 ms behind the plant's stamps while the plant kept time"]
    too_few = '+1 mm: 3 ms, but only 2 of 240 samples commanded in time, too few to judge ' \
        'the hold (the loop ran late)'
    assert conformance_passed(_doc({}, [])) is True
    assert conformance_passed(_doc({'rate /clock': '400.0 Hz received, 500.0 Hz by stamps',
                                    'response to a +valve step': too_few}, late)) is False
    for failed, notes in (({'rate /clock': '400 Hz received'}, []),  # no note: the plant's
                          ({'stamps track the wall clock': 'drifts 600.0 ms'}, late),
                          ({'response to a -valve step': '+1 mm: never followed (median '
                            '0 N)'}, late),
                          ({'recovery when commands return': '+1 mm: 90 ms, then held on '
                            '20.0 %'}, late),
                          ({'fallback when commands are lost': 'never'}, late)):
        with pytest.raises(AssertionError):
            conformance_passed(_doc(failed, notes))
