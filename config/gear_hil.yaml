# gear_hil default parameters (SI units, in every name).
# Airframe: Table 2 of Sivakumar & Haran (2015). Actuator: documented choices, see
# docs/model.md (the paper gives none). Controller: the paper's PID gains.
# Use with: gear-hil simulate --params config/gear_hil.yaml (any subset of keys works).
airframe:
  fuselage_mass_kg: 22000.0
  pitch_inertia_kg_m2: 100000.0
  roll_inertia_kg_m2: 65000.0
  cg_to_nose_m: 7.76
  cg_to_main_m: 1.94
  cg_to_left_main_m: 3.8425
  cg_to_right_main_m: 3.8425
  nose:
    unsprung_mass_kg: 130.0
    strut_stiffness_n_per_m: 673000.0
    strut_damping_n_s_per_m: 143000.0
    tyre_stiffness_n_per_m: 1590000.0
    tyre_damping_n_s_per_m: 4066.0
  left_main:
    unsprung_mass_kg: 260.0
    strut_stiffness_n_per_m: 408000.0
    strut_damping_n_s_per_m: 625000.0
    tyre_stiffness_n_per_m: 1590000.0
    tyre_damping_n_s_per_m: 4066.0
  right_main:
    unsprung_mass_kg: 260.0
    strut_stiffness_n_per_m: 408000.0
    strut_damping_n_s_per_m: 625000.0
    tyre_stiffness_n_per_m: 1590000.0
    tyre_damping_n_s_per_m: 4066.0
actuator:
  discharge_coefficient: 0.6
  port_area_gradient_m: 0.02
  supply_pressure_pa: 20700000.0
  return_pressure_pa: 345000.0
  fluid_density_kg_per_m3: 850.0
  force_gain_n_s2_per_m6: 5800000000.0
  spool_limit_m: 0.001
  valve_time_constant_s: 0.0
  transport_delay_s: 0.0
  force_sign: -1.0
controller:
  nose:
    gains:
      kp: 0.1
      ki_per_s: 1.0
      kd_s: 0.0025
    reference_m: 0.0
    derivative_filter_time_constant_s: 0.0025
    output_limit_m: 0.001
    anti_windup: conditional_integration
  left_main:
    gains:
      kp: 0.6
      ki_per_s: 190.0
      kd_s: 1.0e-05
    reference_m: 0.0
    derivative_filter_time_constant_s: 0.0025
    output_limit_m: 0.001
    anti_windup: conditional_integration
  right_main:
    gains:
      kp: 0.6
      ki_per_s: 190.0
      kd_s: 1.0e-05
    reference_m: 0.0
    derivative_filter_time_constant_s: 0.0025
    output_limit_m: 0.001
    anti_windup: conditional_integration
