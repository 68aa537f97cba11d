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

"""The paper's published results (Table 3 of Sivakumar & Haran 2015, model.md §6)."""

#: Grade D at 18 m/s, RMS: key -> (passive, active). Strut travel is one value for all gears.
GRADE_D_18 = {
    'bounce_accel': (0.8551, 0.3859),
    'pitch_accel': (0.0915, 0.0657),
    'roll_accel': (0.1398, 0.0668),
    'bounce_disp': (0.0075, 0.0065),
    'pitch_disp': (0.0004, 0.0003),
    'roll_disp': (0.0004, 0.0003),
    'strut_travel': (0.071, 0.041),
}

#: Reductions quoted by the paper for grade D at 18 m/s, %.
GRADE_D_18_REDUCTION_PCT = {'bounce_accel': 54.87, 'pitch_accel': 28.20, 'roll_accel': 52.22,
                            'strut_travel': 42.25}

#: 5 m/s, RMS: grade -> key -> (passive, active); displacements and travel in metres.
SPEED_5 = {
    'B': {'bounce_accel': (0.3752, 0.2035), 'bounce_disp': (4.10e-3, 3.80e-3),
          'strut_travel': (8.00e-3, 7.50e-3)},
    'C': {'bounce_accel': (0.6419, 0.3006), 'bounce_disp': (11.90e-3, 11.6e-3),
          'strut_travel': (23.5e-3, 23.10e-3)},
    'E': {'bounce_accel': (1.2641, 0.5661), 'bounce_disp': (23.60e-3, 22.5e-3),
          'strut_travel': (45.8e-3, 44.70e-3)},
}
