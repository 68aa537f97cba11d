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


"""A stand-in control law for the tests: no parameters, no linearisation, holds neutral.

On ``sys.path`` (pytest.ini pythonpath): ``from stand_in_laws import NeutralLaw``.
"""

from dataclasses import dataclass

from gear_hil.base.params import Params


@dataclass(frozen=True)
class NoParams(Params):
    """No parameters."""


class NeutralLaw:
    """A law with no parameters, no linearisation and nothing to tune: always 0 m."""

    Params = NoParams
    needs_imu = False

    def __init__(self, params, dt_s):
        self.params, self.dt_s = params, dt_s

    def reset(self):
        """Nothing to clear."""

    def update(self, sample):
        """Hold the valve neutral."""
        return 0.0

    def terms(self):
        """Return the one term: the output, always 0 m."""
        return {'output_m': 0.0}
