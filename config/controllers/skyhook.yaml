# skyhook: the default parameters, per gear (docs/controllers.md).
# The compensated-skyhook law with rho = 0: Q* = c_sky v - k_c s.
# Use with: gear-hil simulate --mode active --controller skyhook \
#               --controller-params config/controllers/skyhook.yaml
# (any subset of keys works; an all_gears section applies to the three gears).
nose:
  damping_fraction: 0.0
  strut_damping_n_s_per_m: 143000.0
  skyhook_damping_n_s_per_m: 50000.0
  spring_n_per_m: 0.0
  velocity_leak_time_constant_s: 2.0
  valve:
    gain_n_per_m2: 2.0e+10
    spool_limit_m: 0.001
    force_sign: -1.0
left_main:
  damping_fraction: 0.0
  strut_damping_n_s_per_m: 625000.0
  skyhook_damping_n_s_per_m: 50000.0
  spring_n_per_m: 0.0
  velocity_leak_time_constant_s: 2.0
  valve:
    gain_n_per_m2: 2.0e+10
    spool_limit_m: 0.001
    force_sign: -1.0
right_main:
  damping_fraction: 0.0
  strut_damping_n_s_per_m: 625000.0
  skyhook_damping_n_s_per_m: 50000.0
  spring_n_per_m: 0.0
  velocity_leak_time_constant_s: 2.0
  valve:
    gain_n_per_m2: 2.0e+10
    spool_limit_m: 0.001
    force_sign: -1.0
