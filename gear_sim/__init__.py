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

"""gear_sim: the 6-DOF airframe plant core (numpy/scipy only, no rclpy)."""

from gear_hil.base.lazy import lazy_exports

#: Where each public name lives; a submodule is imported on first use of one of its names
#: (PEP 562), so that importing ``gear_sim.params`` alone (every node does, for its parameter
#: set) does not load scipy.linalg.
_EXPORTS = {
    'ActuatorParams': 'gear_sim.params',
    'AirframeParams': 'gear_sim.params',
    'AirframePlant': 'gear_sim.plant',
    'DOF': 'gear_sim.model',
    'DiscreteModel': 'gear_sim.plant',
    'GearParams': 'gear_sim.params',
    'OUTPUTS': 'gear_sim.plant',
    'PlantParams': 'gear_sim.params',
    'ROW': 'gear_sim.plant',
    'ServoValve': 'gear_sim.actuator',
    'Signals': 'gear_sim.plant',
    'StateSpace': 'gear_sim.model',
    'discretise': 'gear_sim.plant',
    'geometry_matrix': 'gear_sim.model',
    'state_space': 'gear_sim.model',
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
