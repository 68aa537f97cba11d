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

"""Tests of gear_hil.nodes.lifecycle: a managed node is configured, then activated, over DDS."""

from gear_hil.nodes.lifecycle import LifecycleDriver
import pytest
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn


@pytest.mark.parametrize('refuse', [False, True])
def test_a_managed_node_is_configured_then_activated_or_refuses(ros, refuse):
    calls, refused = [], []

    class Managed(LifecycleNode):
        def on_configure(self, state):
            calls.append('configure')
            return TransitionCallbackReturn.FAILURE if refuse else \
                TransitionCallbackReturn.SUCCESS

        def on_activate(self, state):
            calls.append('activate')
            return TransitionCallbackReturn.SUCCESS

    driver = LifecycleDriver(ros.peer('kit'), '/managed_plant', refused.append)
    assert driver.waiting() == ('/managed_plant not configured; its service '
                                '/managed_plant/change_state is absent')
    assert driver.explain('no sample') == f'no sample (lifecycle: {driver.waiting()})'
    ros.add(Managed('managed_plant', context=ros.ctx))
    done = (lambda: refused) if refuse else (lambda: not driver.pending)
    assert ros.spin_until(done)  # on its timer
    if refuse:
        assert calls == ['configure'] and driver.pending[0][0] == 'configure'
        assert refused == ['lifecycle: /managed_plant refused to configure']
        assert driver.explain(refused[0]) == refused[0]
    else:
        assert calls == ['configure', 'activate'] and driver.waiting() == ''
        assert not refused
