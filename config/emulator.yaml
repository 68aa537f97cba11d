# plant_node as a hardware emulator: what a rig's sensors and servo valves would do.
# ros2 run gear_hil plant_node --ros-args --params-file config/emulator.yaml
# Only these parameters differ from the defaults (config/nodes.yaml). docs/interfaces.md,
# "Hardware emulator", gives the meaning and the choice of each value.
# All parameters are read-only. Doubles are written with a decimal point (1.0, not 1).
plant_node:
  ros__parameters:
    realtime: true
    recorders: 0
    plant:
      actuator:
        valve_time_constant_s: 0.003   # servo-valve lag (first order)
        transport_delay_s: 0.001       # command to spool, whole steps
    emulator:
      enabled: true
      seed: 1
      strut_noise_std_m: 2.0e-05       # LVDT noise on s
      strut_rate_noise_std_m_per_s: 0.001
      strut_quantum_m: 1.0e-05         # 10 um resolution
      strut_rate_quantum_m_per_s: 0.0001
      latency_steps: 1                 # measurement delivered one step late
      dropout_probability: 0.001       # one strut sample in a thousand lost
      imu_noise_std_m_per_s2: 0.02     # MEMS accelerometer, ~100 ug/sqrt(Hz) at 500 Hz
      imu_quantum_m_per_s2: 0.005      # ~0.5 mg resolution (16 bits over +/-16 g)
