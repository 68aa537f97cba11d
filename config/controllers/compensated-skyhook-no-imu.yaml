# compensated-skyhook without its skyhook term: the form for a rig bridge without an
# airframe IMU (docs/hardware.md). It keeps almost all of the bounce reduction and needs only
# the strut sample (docs/controllers.md). Every other parameter is the law's default.
# Use with: gear-hil run --controller compensated-skyhook \
#               --controller-params config/controllers/compensated-skyhook-no-imu.yaml
all_gears:
  skyhook_damping_n_s_per_m: 0.0
