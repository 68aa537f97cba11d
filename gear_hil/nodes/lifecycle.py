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

"""Drive a managed (lifecycle) node through its transitions, as ``ros2 lifecycle set`` does.

The conformance kit's node (gear_hil.nodes.conformance) brings a managed plant, such as
the bridge of templates/gear_bridge, from unconfigured to active: it calls the node's
``/<name>/change_state`` service (lifecycle_msgs/srv/ChangeState) with ``configure``,
then ``activate``, each once the service answers and the previous one succeeded. It polls
on a timer of the node's and never blocks the executor.
"""

from __future__ import annotations

from typing import Callable

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState

#: The transitions that bring an unconfigured node to active, in order.
TO_ACTIVE = (('configure', Transition.TRANSITION_CONFIGURE),
             ('activate', Transition.TRANSITION_ACTIVATE))


class LifecycleDriver:
    """Request each transition of ``target`` in turn; ``on_refused(note)`` if one fails."""

    def __init__(self, node, target: str, on_refused: Callable[[str], None],
                 transitions=TO_ACTIVE, period_s: float = 0.5):
        self.target, self.on_refused, self.log = target, on_refused, node.get_logger()
        self.client = node.create_client(ChangeState, f'/{target.lstrip("/")}/change_state')
        self.pending = list(transitions)  # (label, transition id) still to request
        self._call = None
        self.timer = node.create_timer(period_s, self.poll)

    def poll(self) -> None:
        """Request the next transition if its service answers and none is in flight."""
        if self.pending and self._call is None and self.client.service_is_ready():
            label, tid = self.pending[0]
            self._call = self.client.call_async(ChangeState.Request(
                transition=Transition(id=tid)))
            self._call.add_done_callback(lambda f: self._done(label, f))

    def _done(self, label: str, future) -> None:
        self._call = None
        if future.result() is None or not future.result().success:
            self.on_refused(f'lifecycle: {self.target} refused to {label}')
            return
        self.log.info(f'lifecycle: {self.target}: {label} done')
        self.pending.pop(0)
        self.poll()

    def waiting(self) -> str:
        """Say which transition is still to come and whether the service answers ('' if none)."""
        if not self.pending:
            return ''
        state = 'answers' if self.client.service_is_ready() else 'is absent'
        return (f'{self.target} not {self.pending[0][0]}d; its service '
                f'{self.client.srv_name} {state}')

    def explain(self, note: str) -> str:
        """Return ``note`` (why the kit stops) with what is still to come, if anything."""
        if not self.pending or note.startswith('lifecycle:'):
            return note
        return f'{note} (lifecycle: {self.waiting()})'
