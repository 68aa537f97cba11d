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

"""Runway roughness parameters: Table 1 of Sivakumar & Haran (2015) and ``RunwayParams``."""

from __future__ import annotations

from dataclasses import dataclass
import math
from types import MappingProxyType
from typing import Mapping

from gear_hil.base.errors import ParameterError
from gear_hil.base.params import param, Params

#: Correlation wavenumber of the shaping filter, the same for every grade (Table 1).
ALPHA_RAD_PER_M = 0.127

#: Reference spatial frequency of eq. 22 (Table 1).
OMEGA0_RAD_PER_M = 1.0


@dataclass(frozen=True)
class RoadGrade:
    """One row of Table 1.

    Attributes
    ----------
    sigma_m : float
        Standard deviation of the runway elevation, m.
    phi0_m3 : float
        Spatial PSD at the reference frequency, Phi(Omega0), m^3 (eq. 22).
    label : str
        Plain-words description of the grade.

    """

    sigma_m: float
    phi0_m3: float
    label: str


#: Table 1, road roughness by grade (alpha = 0.127 rad/m and Omega0 = 1 rad/m for all).
GRADES: Mapping[str, RoadGrade] = MappingProxyType({
    'A': RoadGrade(0.002, 1.0e-6, 'very good'),
    'B': RoadGrade(0.004, 4.0e-6, 'good'),
    'C': RoadGrade(0.008, 16.0e-6, 'average'),
    'D': RoadGrade(0.016, 64.0e-6, 'poor'),
    'E': RoadGrade(0.032, 256.0e-6, 'very poor'),
})

GRADE_CHOICES = (*GRADES, 'custom')
TRACK_CHOICES = ('independent', 'delayed')


@dataclass(frozen=True)
class RunwayParams(Params):
    """Parameters of the random runway (shaping filter of eqs. 23-24).

    ``tracks`` and ``coherence`` settle gap 2 of the model spec (track layout):

    * ``'independent'``: the nose track is independent of the main tracks;
    * ``'delayed'``: the main tracks share a component with the nose track delayed by
      the wheelbase transit time (a + b) / V (half-aircraft convention).

    In both layouts the left and right main tracks are correlated with coefficient
    ``coherence`` at every lag.
    """

    grade: str = param('D', 'roughness grade of Table 1, or custom to use sigma_m',
                       choices=GRADE_CHOICES)
    sigma_m: float = param(0.0, 'elevation standard deviation, only with grade custom',
                           unit='m', min=0.0)
    alpha_rad_per_m: float = param(ALPHA_RAD_PER_M, 'shaping-filter wavenumber alpha',
                                   unit='rad/m', min=0.0, min_exclusive=True)
    speed_m_per_s: float = param(18.0, 'constant taxi speed V', unit='m/s', min=0.0,
                                 min_exclusive=True)
    tracks: str = param('independent', 'track layout: independent or delayed',
                        choices=TRACK_CHOICES)
    coherence: float = param(0.0, 'correlation gamma of the left and right main tracks',
                             min=0.0, max=1.0)
    seed: int = param(0, 'seed of numpy.random.default_rng', min=0)

    def __post_init__(self) -> None:
        """Validate every field, then the grade / sigma_m combination."""
        super().__post_init__()
        if self.grade == 'custom':
            if not self.sigma_m > 0.0:
                raise ParameterError('sigma_m', f'must be > 0 with grade custom, '
                                     f'got {self.sigma_m!r}')
        elif self.sigma_m != 0.0:
            raise ParameterError('sigma_m', f'is only used with grade custom (grade is '
                                 f'{self.grade!r}); leave it at 0.0 or set grade: custom')

    @property
    def effective_sigma_m(self) -> float:
        """Elevation standard deviation actually used, m (Table 1 or ``sigma_m``)."""
        if self.grade == 'custom':
            return self.sigma_m
        return GRADES[self.grade].sigma_m

    @property
    def corner_rad_per_s(self) -> float:
        """Temporal corner frequency alpha * V of the shaping filter, rad/s."""
        return self.alpha_rad_per_m * self.speed_m_per_s

    @property
    def correlation_time_s(self) -> float:
        """Correlation time 1 / (alpha * V) of the elevation, s."""
        return 1.0 / self.corner_rad_per_s

    @property
    def coherence_weights(self) -> tuple[float, float]:
        """Weights (sqrt(gamma), sqrt(1 - gamma)) of the shared and own main components."""
        return math.sqrt(self.coherence), math.sqrt(1.0 - self.coherence)
