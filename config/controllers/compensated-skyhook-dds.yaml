# compensated-skyhook as it runs over DDS today: without its skyhook term, which needs the
# airframe IMU that contract v1 does not carry yet (docs/controllers.md, "Over DDS").
# Every other parameter is the law's default.
# Use with: gear-hil run --controller compensated-skyhook \
#               --controller-params config/controllers/compensated-skyhook-dds.yaml
all_gears:
  skyhook_damping_n_s_per_m: 0.0
