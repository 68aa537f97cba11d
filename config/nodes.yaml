# ROS 2 parameters of every gear_hil node, lockstep, grade D at 18 m/s, active (defaults).
# ros2 run gear_hil plant_node    --ros-args --params-file config/nodes.yaml
# ros2 run gear_hil runway_node   --ros-args --params-file config/nodes.yaml
# ros2 run gear_hil pid_node      --ros-args --params-file config/nodes.yaml -r __node:=pid_nose
#   (likewise pid_left_main, pid_right_main: the section names the gear; `controller: pid`
#   is the law: for another, replace the `pid` group by a `law` group, docs/controllers.md)
# ros2 run gear_hil recorder_node --ros-args --params-file config/nodes.yaml
# All parameters are read-only. Doubles are written with a decimal point (1.0, not 1).
plant_node:
  ros__parameters:
    plant:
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
    realtime: false
    dt_s: 0.001
    duration_s: 30.0
    recorders: 1
    viewers: 0
    realtime_priority: 50
    cpu_affinity: ''
    cpu_dma_latency_us: -1
    start_time_s: 0.0
    command_timeout_s: 0.02
    controller_timeout_s: 2.0
    on_controller_loss: fail
    emulator:
      enabled: false
      seed: 0
      strut_noise_std_m: 0.0
      strut_rate_noise_std_m_per_s: 0.0
      strut_quantum_m: 0.0
      strut_rate_quantum_m_per_s: 0.0
      latency_steps: 0
      dropout_probability: 0.0
      imu_noise_std_m_per_s2: 0.0
      imu_quantum_m_per_s2: 0.0
    publish_imu: false
runway_node:
  ros__parameters:
    runway:
      grade: D
      sigma_m: 0.0
      alpha_rad_per_m: 0.127
      speed_m_per_s: 18.0
      tracks: independent
      coherence: 0.0
      seed: 0
    realtime: false
    dt_s: 0.001
    duration_s: 30.0
    wheelbase_m: 9.7
    lookahead_steps: 200
    profile_csv: ''
    cpu_affinity: ''
recorder_node:
  ros__parameters:
    output_path: bags/recording.mcap
    expected_steps: 30000
    imu: false
    controller_state: true
    realtime: false
    rosout: false
    flush_period_s: 0.5
    cpu_affinity: ''
pid_nose:
  ros__parameters:
    gear: nose
    controller: pid
    passive: false
    realtime: false
    dt_s: 0.001
    realtime_priority: 50
    cpu_affinity: ''
    safety:
      strut_timeout_s: 0.0
      strut_range_m: 0.5
      strut_rate_range_m_per_s: 10.0
      resume_after_samples: 3
      imu_wait_s: 2.0
    command_limit_m: 0.001
    publish_state: true
    pid:
      gains:
        kp: 0.1
        ki_per_s: 1.0
        kd_s: 0.0025
      reference_m: 0.0
      derivative_filter_time_constant_s: 0.0025
      output_limit_m: 0.001
      anti_windup: conditional_integration
pid_left_main:
  ros__parameters:
    gear: left_main
    controller: pid
    passive: false
    realtime: false
    dt_s: 0.001
    realtime_priority: 50
    cpu_affinity: ''
    safety:
      strut_timeout_s: 0.0
      strut_range_m: 0.5
      strut_rate_range_m_per_s: 10.0
      resume_after_samples: 3
      imu_wait_s: 2.0
    command_limit_m: 0.001
    publish_state: true
    pid:
      gains:
        kp: 0.6
        ki_per_s: 190.0
        kd_s: 1.0e-05
      reference_m: 0.0
      derivative_filter_time_constant_s: 0.0025
      output_limit_m: 0.001
      anti_windup: conditional_integration
pid_right_main:
  ros__parameters:
    gear: right_main
    controller: pid
    passive: false
    realtime: false
    dt_s: 0.001
    realtime_priority: 50
    cpu_affinity: ''
    safety:
      strut_timeout_s: 0.0
      strut_range_m: 0.5
      strut_rate_range_m_per_s: 10.0
      resume_after_samples: 3
      imu_wait_s: 2.0
    command_limit_m: 0.001
    publish_state: true
    pid:
      gains:
        kp: 0.6
        ki_per_s: 190.0
        kd_s: 1.0e-05
      reference_m: 0.0
      derivative_filter_time_constant_s: 0.0025
      output_limit_m: 0.001
      anti_windup: conditional_integration
