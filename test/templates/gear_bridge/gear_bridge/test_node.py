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
# starts the six-process stack, in real time
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.realtime]


def test_the_template_bridge_passes_the_kit_at_500_hz(gear_hil_cli, conformance_passed):
    # The bridge is started from the template's source tree, unconfigured; the kit drives
    # configure and activate through its change_state service (--lifecycle).
    plant = (f'env PYTHONPATH={BRIDGE}:{ROOT} {sys.executable} -m gear_bridge.node '
             '--ros-args -p dt_s:=0.002')
    proc = gear_hil_cli('conformance', '--plant', plant, '--lifecycle', 'gear_bridge',
                        '--rate', 500, '--json', '--quiet',
                        '--domain-id', os.environ['ROS_DOMAIN_ID'])
    doc = json.loads(proc.stdout)
    checks = {c['name']: c for c in doc['checks']}
    # Every check passes (or the kit says it was starved: only its timing checks may fail).
    assert proc.returncode == (0 if conformance_passed(doc) else 1), proc.stderr
    assert 'statuses from gear_bridge' in checks['diagnostics published']['measured']
    assert 'gear_bridge: level 2 "left_main: stale valve command, safe position"' in \
        checks['command loss reported']['measured']
    log = (Path(doc['logs']) / 'conformance.log').read_text()
    assert 'lifecycle: gear_bridge: configure done' in log
    assert 'lifecycle: gear_bridge: activate done' in log
    assert doc['exit_codes']['plant'] == 0  # stopped by SIGINT: the safe position, then closed
