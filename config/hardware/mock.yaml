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
fall_height_m: 0.35               # base lower than this, or tilted more, or a link other than the
fall_tilt_rad: 0.6                # feet on the floor: fallen
obstacles_mjcf: ""                # extra <worldbody> MJCF for a scenario's obstacles
