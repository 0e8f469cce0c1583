# The mock robot (hardware/mock): MuJoCo physics of the project's own HRP-2-class model.
# Paths are relative to this file.
robot: ../robots/hrp2/hrp2.yaml   # URDF, half-sitting posture and base pose, contacts, armature
servo_map: hrp2.yaml              # the same joint map as the real servo layer: gains, limits
rate_hz: 200                      # the bridge's servo period (HRP-2: 5 ms)
physics_rate_hz: 1000             # physics step and joint PD servo rate
realtime: false                   # true: wait_for_period sleeps to absolute deadlines (bridge)
floor_friction: 1.0
# Like the real robot, it hangs from a crane at servo-on; the crane (a soft spring-damper on the
# base, not a weld) starts lowering this long after servo-on, and its force fades to zero.
crane: true
crane_release_after_s: 5.5        # the servo-on gain ramp (5 s) plus a margin
crane_lower_s: 1.0
# Fall rule (latched, once the crane has let go): the base lower than fall_height_m or tilted more
# than fall_tilt_rad, or a link that is no contact body (the scenario's contacts, `mcpc bridge
# --scenario`; else the feet) touching the floor or an obstacle, or a contact body not active in
# the current phase (JointReference.active_contacts) pressing on the world with more than
# unplanned_contact_force_n for longer than unplanned_contact_grace_s (a foot landing a few periods
# early is not a fall). A contact body is its link and the links below it that are no contact body
# of their own (a hand's gripper), as the force sensor at its wrist or ankle sees them.
fall_height_m: 0.35
fall_tilt_rad: 0.6
unplanned_contact_force_n: 100.0
unplanned_contact_grace_s: 0.1
obstacles_mjcf: ""                # extra <worldbody> MJCF (a scenario's obstacles come by --scenario)
# The sensors HRP-2 has: the chest IMU (gyro, accelerometer) on imu_link, a 6-axis force sensor in
# every ankle and wrist (measured in the contact frame). MuJoCo's values plus white Gaussian noise
# of these standard deviations (per axis, per servo period) and a constant gyro bias, drawn from
# one generator seeded with `seed` (repeatable runs). enabled: false gives the exact values.
imu_link: CHEST_LINK1
sensor_noise:
  enabled: true
  seed: 1
  gyro_rad_s: 0.002               # a MEMS rate gyro at 200 Hz
  gyro_bias_rad_s: [0.004, -0.003, 0.002]
  accel_m_s2: 0.03
  force_n: 2.0                    # 6-axis force sensor (JR3-class), per axis
  torque_nm: 0.2
  encoder_rad: 0.0                # the joint encoders: exact (HRP-2: ~1e-5 rad after the gears)
