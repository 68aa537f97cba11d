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

"""The plan of ``gear-hil conformance``: the kit node's parameters (pure, no clock).

The kit (gear_hil.nodes.conformance) follows a :class:`Plan` of phases in plant time for
one gear and judges the plant against its :class:`Limits`; the phases and the checks are
described in gear_hil.stack.conformance. Part of the contract: the node declares the
plan as ROS parameters (gear_hil.contract.node_params.ConformanceNodeParams) and the
launcher builds the same class.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import param, Params
import numpy as np

PHASES = ('warmup', 'plus', 'minus', 'hold', 'loss', 'recover', 'relay')


@dataclass(frozen=True)
class Limits(Params):
    """Pass/fail limits of the checks."""

    rate_tolerance: float = param(0.05, 'allowed relative error of the message rate against '
                                  '1/dt', min=0.0, max=1.0, min_exclusive=True)
    grid_tolerance_ns: int = param(1000, 'allowed distance of a stamp from the step grid '
                                   'round(k dt)', min=0)
    wall_spread_s: float = param(0.5, 'allowed drift of receive time minus stamp (its '
                                 'smallest value per second of plant time): stamps track '
                                 'the wall clock', unit='s', min=0.0, min_exclusive=True)
    response_time_s: float = param(0.1, 'time for the strut effort to follow a valve step '
                                   'with the contract sign', unit='s', min=0.0,
                                   min_exclusive=True)
    min_force_n: float = param(100.0, '|effort| that counts as following a valve step',
                               unit='N', min=0.0, min_exclusive=True)
    hold_fraction: float = param(0.9, 'share of the samples commanded in time (see '
                                 'hold_steps), from the first that follows a valve step to '
                                 'its end, that must follow it', min=0.0, max=1.0,
                                 min_exclusive=True)
    hold_steps: int = param(2, 'steps a bridge must keep using a valve command before it may '
                            'fall back for want of a newer one (command_timeout_s >= '
                            '(hold_steps - 1) dt): a sample is left out of the step '
                            'responses only if none of the answers of the kit to the '
                            'hold_steps samples before it arrived in time', min=1,
                            max=1000)
    fallback_time_s: float = param(0.1, 'time for the effort to reach ~0 N (safe position) '
                                   'after the commands stop', unit='s', min=0.0,
                                   min_exclusive=True)
    zero_fraction: float = param(0.05, '~0 N means |effort| below this fraction of the '
                                 'median |effort| of the +step response (plus and hold '
                                 'phases, samples commanded in time)', min=0.0, max=1.0,
                                 min_exclusive=True)
    report_time_s: float = param(2.0, 'the plant reports the lost commands on /diagnostics '
                                 '(level WARN or ERROR) within this time of the loss '
                                 'window', unit='s', min=0.0, min_exclusive=True)
    force_sign: float = param(-1.0, 'contract porting: sign of the effort for a positive '
                              'spool command (docs/interfaces.md: -1)', choices=(-1.0, 1.0))


@dataclass(frozen=True)
class Plan(Params):
    """The kit's timeline in plant time (s from the first strut sample) and its limits."""

    duration_s: float = param(6.0, 'plant time the kit observes', unit='s', min=0.0,
                              min_exclusive=True, max=3600.0)
    rate_hz: float = param(100.0, 'expected step rate 1/dt of the plant', unit='Hz',
                           min=1.0, max=10000.0)
    gear: str = param('left_main', 'the gear whose commands the kit overrides and withholds',
                      choices=GEARS)
    step_m: float = param(0.0005, 'spool displacement of the valve steps (within the valve '
                          'limits)', unit='m', min=0.0, min_exclusive=True, max=0.01)
    warmup_s: float = param(1.0, 'controllers only, before the first step', unit='s',
                            min=0.0)
    step_s: float = param(0.5, 'length of the +step and of the -step', unit='s', min=0.0,
                          min_exclusive=True)
    hold_s: float = param(0.5, '+step held before the commands stop', unit='s', min=0.0,
                          min_exclusive=True)
    loss_s: float = param(1.0, 'commands withheld for this long', unit='s', min=0.0,
                          min_exclusive=True)
    recover_s: float = param(0.5, '+step after the commands return', unit='s', min=0.0,
                             min_exclusive=True)
    limits: Limits = param(Limits(), 'pass/fail limits')

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.duration_s < self.bounds()[-1] + 0.5:
            raise ParameterError('duration_s', f'must be >= {self.bounds()[-1] + 0.5:g} s '
                                 f'(the phases end at {self.bounds()[-1]:g} s), '
                                 f'got {self.duration_s:g}')

    @property
    def dt_s(self) -> float:
        """The step, 1/rate."""
        return 1.0 / self.rate_hz

    def bounds(self) -> tuple[float, ...]:
        """Start times of the phases warmup .. relay (s)."""
        out = [0.0]
        for length in (self.warmup_s, self.step_s, self.step_s, self.hold_s, self.loss_s,
                       self.recover_s):
            out.append(out[-1] + length)
        return tuple(out)

    def window(self, phase: str) -> tuple[float, float]:
        """Return (start, end) of a phase in plant time (s)."""
        b = self.bounds() + (self.duration_s,)
        i = PHASES.index(phase)
        return b[i], b[i + 1]

    def phase_at(self, t_s: float) -> str:
        """Return the phase at plant time ``t_s`` (s from the first sample)."""
        b = self.bounds()
        i = int(np.searchsorted(b, t_s, side='right')) - 1
        return PHASES[max(i, 0)]

    def command(self, t_s: float) -> float | None:
        """Return what the kit sends the tested gear at ``t_s``: spool (m), or None: relay.

        Returns ``math.nan`` during the loss window: nothing is sent.
        """
        phase = self.phase_at(t_s)
        if phase in ('warmup', 'relay'):
            return None
        if phase == 'loss':
            return math.nan
        return -self.step_m if phase == 'minus' else self.step_m
