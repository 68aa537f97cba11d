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

from gear_hil.base.lazy import lazy_exports

#: Where each public name lives; a submodule is imported on first use of one of its names
#: (PEP 562), so that importing ``runway_gen.params`` alone (every node does, for its parameter
#: set) does not load scipy.signal.
_EXPORTS = {
    'ALPHA_RAD_PER_M': 'runway_gen.params',
    'GRADES': 'runway_gen.params',
    'Profile': 'runway_gen.profile',
    'ProfileError': 'runway_gen.errors',
    'ProfileRunway': 'runway_gen.profile',
    'RoadGrade': 'runway_gen.params',
    'RunwayBlock': 'runway_gen.base',
    'RunwayError': 'runway_gen.errors',
    'RunwayGenerator': 'runway_gen.generator',
    'RunwayParams': 'runway_gen.params',
    'RunwaySource': 'runway_gen.base',
    'autocorrelation': 'runway_gen.shaping',
    'bump_profile': 'runway_gen.profile',
    'ou_coefficients': 'runway_gen.shaping',
    'ou_propagate': 'runway_gen.shaping',
    'psd_one_sided_per_hz': 'runway_gen.shaping',
    'psd_two_sided': 'runway_gen.shaping',
    'simulate_unit_ou': 'runway_gen.shaping',
    'write_profile_csv': 'runway_gen.profile',
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
