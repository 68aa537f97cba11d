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

"""runway_node: runway excitation over DDS (a thin shell over RunwayGenerator).

With ``profile_csv`` it plays a measured profile (or a bump) instead (ProfileRunway).

Driven by /clock: on t_k it publishes the excitation up to step k + lookahead_steps (one
sample per tick once ahead, so the plant never meets a burst), and the runway is never on
the critical path of a lockstep step. The samples are exactly those of
the offline simulator with the same seed (the generator is chunk-invariant).

A runway_node started (or restarted) in the middle of a run, whose first /clock is t_k with
k > 0, publishes from step k on: the samples before k are generated and discarded, so it
continues the same runway for the current time instead of replaying it from t = 0.
"""

from __future__ import annotations

import os

from gear_hil.base.errors import ParameterError
from gear_hil.contract import messages as itf
from gear_hil.contract.node_params import RunwayNodeParams
from gear_hil.contract.ros_params import declare_params
from gear_hil.nodes.runner import lean, run_node
import numpy as np
from rclpy.node import Node
from runway_gen.errors import ProfileError
from runway_gen.generator import RunwayGenerator
from runway_gen.profile import Profile, ProfileRunway
# The filter's module, loaded now rather than at the first /clock (runway_gen.shaping loads
# it on first use, about 1 s): the plant waits for step 0's sample only so long.
import scipy.signal  # noqa: F401

BLOCK_STEPS = 500


class RunwayNode(Node):
    """Publishes /runway/excitation, stamped t_k, ahead of the clock."""

    NODE_NAME = 'runway_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        self.cfg = declare_params(self, RunwayNodeParams)
        self.n_steps = int(round(self.cfg.duration_s / self.cfg.dt_s))
        self.gen = self._source()
        self.pub = itf.publisher_factory(self, self.cfg.realtime)(itf.RUNWAY)
        self.pub_diag = itf.publisher_factory(self, self.cfg.realtime)(itf.DIAGNOSTICS)
        self.status_name = itf.status_name(self.get_name(), itf.RUNWAY_TASK)
        self.raw = itf.RAW[itf.RUNWAY]  # the hot path is raw CDR (itf.RawTopic)
        self._rows_of, self._row_list = None, []
        self.unreadable = 0  # /clock messages that were no Clock
        self.sent = 0  # samples published so far
        self.block_start = 0
        self.block = self.gen.generate(0)
        itf.subscription_factory(self, self.cfg.realtime, raw=True)(itf.CLOCK, self._on_clock)

    def _source(self):
        """Return the random runway, or the profile of ``profile_csv`` if long enough."""
        if not self.cfg.profile_csv:
            return RunwayGenerator(self.cfg.runway, self.cfg.dt_s, self.cfg.wheelbase_m)
        path = os.path.abspath(os.path.expanduser(self.cfg.profile_csv))
        try:
            source = ProfileRunway(Profile.from_csv(path), self.cfg.runway.speed_m_per_s,
                                   self.cfg.dt_s, self.cfg.wheelbase_m)
            source.check_covers(self.n_steps)
        except ProfileError as exc:
            raise ParameterError('profile_csv', str(exc)) from None
        self.get_logger().info(f'runway profile {path}')
        return source

    def _on_clock(self, data: bytes) -> None:
        try:
            clock_ns = itf.RAW[itf.CLOCK].decode(data)[0]
        except itf.BadSample as bad:  # no time to go by: dropped, the first one logged
            self.unreadable += 1
            if self.unreadable == 1:
                self.get_logger().error(f'{bad}: dropped')
            return
        k = itf.step_of(clock_ns, self.cfg.dt_s)
        if self.sent == 0 and k > 0:
            self._skip_to(min(k, self.n_steps))
        end = min(k + self.cfg.lookahead_steps, self.n_steps)
        while self.sent < end:
            if self.sent - self.block_start >= self.block.n_steps:
                # One generator call per block of BLOCK_STEPS, not one per step.
                self.block_start = self.gen.steps_generated
                self.block = self.gen.generate(min(BLOCK_STEPS, self.n_steps - self.block_start))
            j = self.sent - self.block_start
            t_ns = itf.step_time_ns(self.sent, self.cfg.dt_s)
            self.pub.publish(self.raw.encode(t_ns, self._rows()[j]))
            self.sent += 1
            if self.sent % 1000 == 0 or self.sent == self.n_steps:  # about once a second
                self.pub_diag.publish(itf.diagnostics_msg(
                    clock_ns, self.status_name, itf.OK, 'running',
                    {'published_up_to_step': self.sent, 'steps_total': self.n_steps,
                     'unreadable_clock': self.unreadable}))

    def _rows(self) -> list:
        """Return the block's samples as rows (ug of each gear, then ug_dot), made once."""
        if self._rows_of is not self.block:
            self._rows_of, self._row_list = self.block, np.hstack(
                [self.block.elevation_m, self.block.rate_m_per_s]).tolist()
        return self._row_list

    def _skip_to(self, k: int) -> None:
        """Join a run at step k: draw the runway up to k without publishing it."""
        while self.gen.steps_generated < k:
            self.gen.generate(min(BLOCK_STEPS, k - self.gen.steps_generated))
        self.block_start, self.block = k, self.gen.generate(0)
        self.sent = k
        self.get_logger().info(f'joined the run at step {k}: publishing from t = '
                               f'{k * self.cfg.dt_s:.3f} s')


def main(args=None):
    """Entry point of runway_node."""
    raise SystemExit(run_node(RunwayNode, args))


if __name__ == '__main__':
    main()
