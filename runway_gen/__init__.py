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

"""runway_gen: runway roughness excitation for the landing-gear model (pure numpy/scipy).

Random runways follow the shaping filter of Sivakumar & Haran (2015), eqs. 23-24 and
Table 1, sampled exactly (:mod:`runway_gen.shaping`); :class:`RunwayGenerator` lays out
the nose, left-main and right-main tracks. Deterministic runways (CSV files, 1 - cos
bumps) come from :mod:`runway_gen.profile`. Both return :class:`RunwayBlock` arrays,
time-major, last axis [nose, left_main, right_main].
"""

from runway_gen.base import RunwayBlock, RunwaySource
from runway_gen.errors import ProfileError, RunwayError
from runway_gen.generator import RunwayGenerator
from runway_gen.params import ALPHA_RAD_PER_M, GRADES, RoadGrade, RunwayParams
from runway_gen.profile import bump_profile, Profile, ProfileRunway, write_profile_csv
from runway_gen.shaping import (autocorrelation, ou_coefficients, ou_propagate,
                                psd_one_sided_per_hz, psd_two_sided, simulate_unit_ou)

__all__ = [
    'ALPHA_RAD_PER_M', 'GRADES', 'Profile', 'ProfileError', 'ProfileRunway',
    'RoadGrade', 'RunwayBlock', 'RunwayError', 'RunwayGenerator', 'RunwayParams',
    'RunwaySource', 'autocorrelation', 'bump_profile', 'ou_coefficients', 'ou_propagate',
    'psd_one_sided_per_hz', 'psd_two_sided', 'simulate_unit_ou', 'write_profile_csv',
]
