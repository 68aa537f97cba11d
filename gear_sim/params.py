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

"""Airframe and actuator parameters: frozen, validated, SI units in every name.

Defaults are Table 2 of Sivakumar & Haran (2015) for the airframe, and the documented
choices of ``docs/model.md`` for the servo-valve actuator (the paper gives none).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from gear_hil.base.errors import ParameterError
from gear_hil.base.params import param, Params


@dataclass(frozen=True)
class GearParams(Params):
    """One landing gear: unsprung mass, shock strut and tyre (Table 2)."""

    unsprung_mass_kg: float = param(260.0, 'unsprung mass m_i (piston + tyre)', unit='kg',
                                    min=0.0, min_exclusive=True)
    strut_stiffness_n_per_m: float = param(4.08e5, 'shock-strut stiffness ks_i', unit='N/m',
                                           min=0.0, min_exclusive=True)
    strut_damping_n_s_per_m: float = param(6.25e5, 'shock-strut damping cs_i', unit='N s/m',
                                           min=0.0)
    tyre_stiffness_n_per_m: float = param(1.59e6, 'tyre stiffness kt_i', unit='N/m',
                                          min=0.0, min_exclusive=True)
    tyre_damping_n_s_per_m: float = param(4066.0, 'tyre damping ct_i', unit='N s/m', min=0.0)


NOSE_GEAR = GearParams(130.0, 6.73e5, 1.43e5, 1.59e6, 4066.0)
MAIN_GEAR = GearParams(260.0, 4.08e5, 6.25e5, 1.59e6, 4066.0)


@dataclass(frozen=True)
class AirframeParams(Params):
    """Fuselage inertia, gear geometry and the three gears (Table 2)."""

    fuselage_mass_kg: float = param(22000.0, 'fuselage (sprung) mass M', unit='kg',
                                    min=0.0, min_exclusive=True)
    pitch_inertia_kg_m2: float = param(100e3, 'pitch moment of inertia Iyy', unit='kg m^2',
                                       min=0.0, min_exclusive=True)
    roll_inertia_kg_m2: float = param(65e3, 'roll moment of inertia Ixx', unit='kg m^2',
                                      min=0.0, min_exclusive=True)
    cg_to_nose_m: float = param(7.76, 'a: CG to nose gear, longitudinal', unit='m',
                                min=0.0, min_exclusive=True)
    cg_to_main_m: float = param(1.94, 'b: CG to main-gear axle line, longitudinal', unit='m',
                                min=0.0, min_exclusive=True)
    cg_to_left_main_m: float = param(3.8425, 'd: CG to left main gear, lateral', unit='m',
                                     min=0.0, min_exclusive=True)
    cg_to_right_main_m: float = param(3.8425, 'e: CG to right main gear, lateral', unit='m',
                                      min=0.0, min_exclusive=True)
    nose: GearParams = param(NOSE_GEAR, 'nose gear')
    left_main: GearParams = param(MAIN_GEAR, 'left main gear')
    right_main: GearParams = param(MAIN_GEAR, 'right main gear')

    @property
    def nose_lateral_offset_m(self) -> float:
        """Return h = d - e, the nose gear lateral lever arm in the roll equation (model.md §1)."""
        return self.cg_to_left_main_m - self.cg_to_right_main_m

    @property
    def wheelbase_m(self) -> float:
        """Return a + b, the longitudinal distance from the nose gear to the main gears."""
        return self.cg_to_nose_m + self.cg_to_main_m

    @property
    def gears(self) -> tuple[GearParams, GearParams, GearParams]:
        """The three gears in the order of :data:`GEARS`."""
        return (self.nose, self.left_main, self.right_main)


@dataclass(frozen=True)
class ActuatorParams(Params):
    """Servo valve and active force law (model.md §3, after Sharp).

    Qflow = Cd w l sqrt((p_supply - p_return) / rho) and Q = sign ka Qflow |Qflow|, so
    Q = sign K l |l| with K = ka (Cd w)^2 (p_supply - p_return) / rho. Sources and the
    reasoning behind every default are in docs/model.md ("Actuator constants").
    """

    discharge_coefficient: float = param(
        0.6, 'Cd, servo-valve orifice discharge coefficient (sharp-edged, turbulent)',
        min=0.0, min_exclusive=True, max=1.0)
    port_area_gradient_m: float = param(
        0.02, 'w, spool port area gradient (full annulus of a 6.4 mm spool)', unit='m',
        min=0.0, min_exclusive=True)
    supply_pressure_pa: float = param(
        20.7e6, 'p_accum, accumulator / system supply pressure (3000 psi)', unit='Pa',
        min=0.0, min_exclusive=True)
    return_pressure_pa: float = param(
        0.345e6, 'p_res, pressurised reservoir (return) pressure (50 psi)', unit='Pa', min=0.0)
    fluid_density_kg_per_m3: float = param(
        850.0, 'rho, MIL-PRF-5606 hydraulic fluid density', unit='kg/m^3',
        min=0.0, min_exclusive=True)
    force_gain_n_s2_per_m6: float = param(
        5.8e9, 'ka, active-force coefficient of Q = ka Qflow|Qflow|', unit='N s^2/m^6', min=0.0)
    spool_limit_m: float = param(
        0.001, 'servo-valve spool travel limit (+/-)', unit='m', min=0.0, min_exclusive=True)
    valve_time_constant_s: float = param(
        0.0, 'first-order servo-valve lag (0 = ideal valve)', unit='s', min=0.0, max=1.0)
    transport_delay_s: float = param(
        0.0, 'pure time delay from command to spool, rounded to whole steps', unit='s',
        min=0.0, max=1.0)
    force_sign: float = param(
        -1.0, 'valve porting: -1 means a positive spool displacement extends the strut '
        '(negative feedback with e = r - s); +1 reverses the porting', choices=(-1.0, 1.0))

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.supply_pressure_pa > self.return_pressure_pa:
            raise ParameterError('return_pressure_pa',
                                 'must be below supply_pressure_pa')

    @property
    def max_flow_m3_per_s(self) -> float:
        """Valve flow at full spool travel."""
        return self.discharge_coefficient * self.port_area_gradient_m * self.spool_limit_m \
            * math.sqrt((self.supply_pressure_pa - self.return_pressure_pa)
                        / self.fluid_density_kg_per_m3)

    @property
    def force_per_spool_squared_n_per_m2(self) -> float:
        """K in Q = sign K l |l|."""
        return self.force_gain_n_s2_per_m6 * (
            self.discharge_coefficient * self.port_area_gradient_m) ** 2 * (
            self.supply_pressure_pa - self.return_pressure_pa) / self.fluid_density_kg_per_m3

    @property
    def max_force_n(self) -> float:
        """Magnitude of the active force at full spool travel."""
        return self.force_gain_n_s2_per_m6 * self.max_flow_m3_per_s ** 2


@dataclass(frozen=True)
class PlantParams(Params):
    """Everything the plant needs: airframe and actuator."""

    airframe: AirframeParams = param(AirframeParams(), 'airframe (Table 2)')
    actuator: ActuatorParams = param(ActuatorParams(), 'servo-valve actuator')
