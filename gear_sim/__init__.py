"""gear_sim: the 6-DOF airframe plant core (numpy/scipy only, no rclpy)."""

from gear_sim.actuator import ServoValve
from gear_sim.model import DOF, StateSpace, geometry_matrix, state_space
from gear_sim.params import ActuatorParams, AirframeParams, GearParams, PlantParams
from gear_sim.plant import OUTPUTS, ROW, AirframePlant, DiscreteModel, Signals, discretise

__all__ = ['ActuatorParams', 'AirframeParams', 'AirframePlant', 'DOF', 'DiscreteModel',
           'GearParams', 'OUTPUTS', 'PlantParams', 'ROW', 'ServoValve', 'Signals', 'StateSpace',
           'discretise', 'geometry_matrix', 'state_space']
