# gear_bridge parameters (gear_bridge/params.py describes each; all read-only).
# ros2 run gear_bridge bridge --ros-args --params-file config/bridge.yaml
gear_bridge:
  ros__parameters:
    driver: fake               # your rig's driver (gear_bridge/driver.py, DRIVERS); no default
    hardware_id: ''            # /diagnostics hardware_id, e.g. 'rig 2, s/n 0042'; '': '<driver> rig'
    dt_s: 0.002                # 500 Hz; the controllers' dt_s must be the same
    command_timeout_s: 0.02    # older commands are stale: the safe position
    spool_limit_m: 0.001       # every command is clipped to +-1 mm
    start_time_s: 0.0
    publish_imu: false         # true: /gear/<gear>/imu from the attachment accelerometers
    realtime_priority: 50      # SCHED_FIFO; 0: normal scheduling
    diagnostics_period_s: 1.0
