# lqr: the default parameters (docs/controllers.md). One set for the three gears: the law
# is centralised (no nose / left_main / right_main / all_gears sections).
# Q* = -K [e, z] / m from a steady-state Kalman filter on s, s_dot (and the IMU with
# use_imu); the spool commands invert the law's valve model.
# Use with: gear-hil simulate --mode active --controller lqr \
#               --controller-params config/controllers/lqr.yaml
# (any subset of keys works). Over DDS one node runs it for the three gears
# (central_controller_node; gear-hil run --controller lqr starts it).
bounce_accel_scale_m_per_s2: 1.0
pitch_accel_scale_rad_per_s2: 0.5
roll_accel_scale_rad_per_s2: 0.7
travel_scale_m: 0.1
force_scale_fraction: 20.0
gain_margin: 1.2
valve:
  gain_n_per_m2: 2.0e+10
  spool_limit_m: 0.001
  force_sign: -1.0
valve_time_constant_s: 0.0
use_imu: false
stroke_noise_m: 1.0e-05
stroke_rate_noise_m_per_s: 0.001
accel_noise_m_per_s2: 0.01
velocity_prior_m_per_s: 0.001
runway_sigma_m: 0.016
runway_bandwidth_rad_per_s: 2.286
