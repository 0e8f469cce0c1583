# HRP-2 joint servos over SocketCAN: CiA 402 drives in cyclic synchronous position mode.
#
# This is mcpc's own HRP-2-class approximation (the real robot's servo parameters are not
# public). Joint order, limits (URDF <limit> plus limits_override), PD gains (servo_gains) and
# reflected rotor inertia (armature = rotor_inertia_kgm2 * gear_ratio^2) are taken from
# config/robots/hrp2/hrp2.yaml and hrp2.urdf so the mock robot and this map agree; gear ratios,
# encoder resolution and rated torques are assumed. Replace with the robot's own calibration
# before use on hardware.
#
# Units: radians, N·m, N·m/rad, N·m·s/rad. encoder_counts_per_rad is motor side after quadrature
# (16000 counts/rev -> 2546.48 counts/rad); joint counts = direction * (q - offset_rad) *
# encoder_counts_per_rad * gear_ratio. Torque PDO fields are per mille of motor_rated_torque_nm
# (object 0x6076), times gear_ratio at the joint.
#
# Bus load (worst-case bit stuffing, 4 PDOs of 8 bytes per drive and cycle, one SYNC, heartbeats
# every 100 ms): 6 drives at 200 Hz on 1 Mbit/s is about 66 %, under the 70 % ceiling checked at
# start-up; 7 drives would be 77 %. Hence five buses of six drives (grippers ride with the torso).
robot: hrp2
rate_hz: 200
master_node: 127
heartbeat: {period_s: 0.1, timeout_s: 0.3}   # producer 0x1017 / consumer 0x1016 times
stale_state_cycles: 3       # consecutive cycles without a drive's state PDOs -> stale-state alarm
state_wait_fraction: 0.5    # read() waits at most half a period for the state PDOs after SYNC
stop_hold_s: 0.2            # controlled stop: hold the measured angle this long, then disable
max_bus_load: 0.70
# Sleep to this long before each deadline, then poll the clock: cuts wake-up jitter on a kernel
# whose timer wake-ups are slow, for the CPU time spent polling (200 Hz: 300 us = 6 % of a core).
# 300 us absorbs wake-up delays up to 300 us; it cannot absorb the millisecond stalls of a shared
# virtual machine or of a non-preemptible kernel (`mcpc bench bridge` reports their causes beside
# missed deadlines). On a PREEMPT_RT kernel with an isolated core 0 suffices. See
# docs/deployment.md.
wake_spin_us: 300
# CPU the servo thread is pinned to (-1: not pinned). On the robot: the core isolated for it
# (isolcpus=N nohz_full=N rcu_nocbs=N), with nothing else pinned there; see docs/deployment.md.
# `mcpc bench bridge` pins its servo loop here and the simulated drives to another CPU.
servo_cpu: 1
safety:
  servo_on_ramp_s: 5.0          # hrpsys practice: gains ramp from 0 over about 5 s
  tracking_error_max_rad: 0.2   # |q - q_ref| beyond this on any joint: stop all servos, alarm
  tracking_check_from_ramp: 0.5 # ... checked once the servo-on ramp is past half (at the first
                                # gains of the ramp a joint sags by design and is pulled back)
  velocity_margin: 1.0
  stale_state_periods: 3
buses:
  - {name: rleg, interface: can0, bitrate: 1000000}
  - {name: lleg, interface: can1, bitrate: 1000000}
  - {name: rarm, interface: can2, bitrate: 1000000}
  - {name: larm, interface: can3, bitrate: 1000000}
  - {name: torso, interface: can4, bitrate: 1000000}   # chest, head, both grippers
  - {name: sensors, interface: can5, bitrate: 1000000} # the IMU and the four force sensors
joints:
  - {name: RLEG_JOINT0, bus: rleg, node: 1, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.125, rotor_inertia_kgm2: 7.8125e-06, kp: 3000, kd: 54.4, position_min_rad: -0.785, position_max_rad: 0.524, velocity_max_rad_s: 4.0, effort_max_nm: 100.0}
  - {name: RLEG_JOINT1, bus: rleg, node: 2, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.25, rotor_inertia_kgm2: 1.9531e-05, kp: 5000, kd: 171, position_min_rad: -0.611, position_max_rad: 0.367, velocity_max_rad_s: 4.0, effort_max_nm: 200.0}
  - {name: RLEG_JOINT2, bus: rleg, node: 3, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.25, rotor_inertia_kgm2: 1.9531e-05, kp: 5000, kd: 159, position_min_rad: -2.182, position_max_rad: 0.733, velocity_max_rad_s: 4.0, effort_max_nm: 200.0}
  - {name: RLEG_JOINT3, bus: rleg, node: 4, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.2, rotor_inertia_kgm2: 1.9531e-05, kp: 5000, kd: 113, position_min_rad: 0.0, position_max_rad: 2.618, velocity_max_rad_s: 4.0, effort_max_nm: 160.0}
  - {name: RLEG_JOINT4, bus: rleg, node: 5, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.2, rotor_inertia_kgm2: 1.1719e-05, kp: 4000, kd: 70.3, position_min_rad: -1.309, position_max_rad: 0.733, velocity_max_rad_s: 4.0, effort_max_nm: 160.0}
  - {name: RLEG_JOINT5, bus: rleg, node: 6, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.125, rotor_inertia_kgm2: 1.1719e-05, kp: 3000, kd: 60.6, position_min_rad: -0.349, position_max_rad: 0.611, velocity_max_rad_s: 4.0, effort_max_nm: 100.0}
  - {name: LLEG_JOINT0, bus: lleg, node: 1, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.125, rotor_inertia_kgm2: 7.8125e-06, kp: 3000, kd: 54.4, position_min_rad: -0.524, position_max_rad: 0.785, velocity_max_rad_s: 4.0, effort_max_nm: 100.0}
  - {name: LLEG_JOINT1, bus: lleg, node: 2, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.25, rotor_inertia_kgm2: 1.9531e-05, kp: 5000, kd: 171, position_min_rad: -0.367, position_max_rad: 0.611, velocity_max_rad_s: 4.0, effort_max_nm: 200.0}
  - {name: LLEG_JOINT2, bus: lleg, node: 3, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.25, rotor_inertia_kgm2: 1.9531e-05, kp: 5000, kd: 159, position_min_rad: -2.182, position_max_rad: 0.733, velocity_max_rad_s: 4.0, effort_max_nm: 200.0}
  - {name: LLEG_JOINT3, bus: lleg, node: 4, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.2, rotor_inertia_kgm2: 1.9531e-05, kp: 5000, kd: 113, position_min_rad: 0.0, position_max_rad: 2.618, velocity_max_rad_s: 4.0, effort_max_nm: 160.0}
  - {name: LLEG_JOINT4, bus: lleg, node: 5, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.2, rotor_inertia_kgm2: 1.1719e-05, kp: 4000, kd: 70.3, position_min_rad: -1.309, position_max_rad: 0.733, velocity_max_rad_s: 4.0, effort_max_nm: 160.0}
  - {name: LLEG_JOINT5, bus: lleg, node: 6, encoder_counts_per_rad: 2546.48, gear_ratio: 160, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.125, rotor_inertia_kgm2: 1.1719e-05, kp: 3000, kd: 60.6, position_min_rad: -0.611, position_max_rad: 0.349, velocity_max_rad_s: 4.0, effort_max_nm: 100.0}
  - {name: CHEST_JOINT0, bus: torso, node: 1, encoder_counts_per_rad: 2546.48, gear_ratio: 100, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.3, rotor_inertia_kgm2: 5.0000e-05, kp: 3000, kd: 118, position_min_rad: -0.785, position_max_rad: 0.785, velocity_max_rad_s: 4.0, effort_max_nm: 150.0}
  - {name: CHEST_JOINT1, bus: torso, node: 2, encoder_counts_per_rad: 2546.48, gear_ratio: 100, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.3, rotor_inertia_kgm2: 5.0000e-05, kp: 3000, kd: 162, position_min_rad: -0.087, position_max_rad: 1.047, velocity_max_rad_s: 4.0, effort_max_nm: 150.0}
  - {name: HEAD_JOINT0, bus: torso, node: 3, encoder_counts_per_rad: 2546.48, gear_ratio: 100, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.02, rotor_inertia_kgm2: 2.0000e-06, kp: 200, kd: 4.76, position_min_rad: -0.785, position_max_rad: 0.785, velocity_max_rad_s: 6.0, effort_max_nm: 10.0}
  - {name: HEAD_JOINT1, bus: torso, node: 4, encoder_counts_per_rad: 2546.48, gear_ratio: 100, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.02, rotor_inertia_kgm2: 2.0000e-06, kp: 200, kd: 5.72, position_min_rad: -0.436, position_max_rad: 0.698, velocity_max_rad_s: 6.0, effort_max_nm: 10.0}
  - {name: RARM_JOINT0, bus: rarm, node: 1, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.1333, rotor_inertia_kgm2: 1.3889e-05, kp: 1500, kd: 50.5, position_min_rad: -3.142, position_max_rad: 1.047, velocity_max_rad_s: 5.0, effort_max_nm: 80.0}
  - {name: RARM_JOINT1, bus: rarm, node: 2, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.1333, rotor_inertia_kgm2: 1.3889e-05, kp: 1500, kd: 58.3, position_min_rad: -1.658, position_max_rad: 0.157, velocity_max_rad_s: 5.0, effort_max_nm: 80.0}
  - {name: RARM_JOINT2, bus: rarm, node: 3, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.0833, rotor_inertia_kgm2: 6.9444e-06, kp: 800, kd: 19.2, position_min_rad: -1.605, position_max_rad: 1.605, velocity_max_rad_s: 5.0, effort_max_nm: 50.0}
  - {name: RARM_JOINT3, bus: rarm, node: 4, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.1, rotor_inertia_kgm2: 6.9444e-06, kp: 800, kd: 21.7, position_min_rad: -2.398, position_max_rad: 0.035, velocity_max_rad_s: 5.0, effort_max_nm: 60.0}
  - {name: RARM_JOINT4, bus: rarm, node: 5, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.0333, rotor_inertia_kgm2: 1.3889e-06, kp: 200, kd: 4.09, position_min_rad: -1.605, position_max_rad: 1.605, velocity_max_rad_s: 5.0, effort_max_nm: 20.0}
  - {name: RARM_JOINT5, bus: rarm, node: 6, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.0333, rotor_inertia_kgm2: 1.3889e-06, kp: 200, kd: 4.25, position_min_rad: -1.396, position_max_rad: 1.396, velocity_max_rad_s: 5.0, effort_max_nm: 20.0}
  - {name: RARM_JOINT6, bus: torso, node: 5, encoder_counts_per_rad: 2546.48, gear_ratio: 100, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.02, rotor_inertia_kgm2: 5.0000e-07, kp: 20, kd: 0.651, position_min_rad: -0.5, position_max_rad: 0.3, velocity_max_rad_s: 3.0, effort_max_nm: 10.0}
  - {name: LARM_JOINT0, bus: larm, node: 1, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.1333, rotor_inertia_kgm2: 1.3889e-05, kp: 1500, kd: 50.5, position_min_rad: -3.142, position_max_rad: 1.047, velocity_max_rad_s: 5.0, effort_max_nm: 80.0}
  - {name: LARM_JOINT1, bus: larm, node: 2, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.1333, rotor_inertia_kgm2: 1.3889e-05, kp: 1500, kd: 58.3, position_min_rad: -0.157, position_max_rad: 1.658, velocity_max_rad_s: 5.0, effort_max_nm: 80.0}
  - {name: LARM_JOINT2, bus: larm, node: 3, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.0833, rotor_inertia_kgm2: 6.9444e-06, kp: 800, kd: 19.2, position_min_rad: -1.605, position_max_rad: 1.605, velocity_max_rad_s: 5.0, effort_max_nm: 50.0}
  - {name: LARM_JOINT3, bus: larm, node: 4, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.1, rotor_inertia_kgm2: 6.9444e-06, kp: 800, kd: 21.7, position_min_rad: -2.398, position_max_rad: 0.035, velocity_max_rad_s: 5.0, effort_max_nm: 60.0}
  - {name: LARM_JOINT4, bus: larm, node: 5, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.0333, rotor_inertia_kgm2: 1.3889e-06, kp: 200, kd: 4.09, position_min_rad: -1.605, position_max_rad: 1.605, velocity_max_rad_s: 5.0, effort_max_nm: 20.0}
  - {name: LARM_JOINT5, bus: larm, node: 6, encoder_counts_per_rad: 2546.48, gear_ratio: 120, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.0333, rotor_inertia_kgm2: 1.3889e-06, kp: 200, kd: 4.25, position_min_rad: -1.396, position_max_rad: 1.396, velocity_max_rad_s: 5.0, effort_max_nm: 20.0}
  - {name: LARM_JOINT6, bus: torso, node: 6, encoder_counts_per_rad: 2546.48, gear_ratio: 100, direction: 1, offset_rad: 0.0, motor_rated_torque_nm: 0.02, rotor_inertia_kgm2: 5.0000e-07, kp: 20, kd: 0.651, position_min_rad: -0.5, position_max_rad: 0.3, velocity_max_rad_s: 3.0, effort_max_nm: 10.0}
# The sensors HRP-2 has beside its encoders, as CAN nodes answering every SYNC with two PDOs of
# three int16 (TPDO1 = 0x180 + node, TPDO2 = 0x280 + node; no NMT, no heartbeat): the chest IMU
# (TPDO1: rate gyro x, y, z in counts of scale_1 rad/s; TPDO2: accelerometer in counts of scale_2
# m/s², specific force, IMU link frame) first, then one 6-axis force/torque sensor per ankle and
# wrist (TPDO1: force in counts of scale_1 N; TPDO2: torque in counts of scale_2 N·m; in `frame`,
# about its origin, the wrench the environment exerts on the robot). On a bus of their own: the
# leg buses are at 66 % with their drives, and two more PDOs would pass the 70 % ceiling; here 5
# nodes x 2 PDOs are about 24 %. Ranges: ±3.3 rad/s, ±33 m/s², ±3277 N, ±328 N·m.
sensors:
  - {kind: imu, link: CHEST_LINK1, bus: sensors, node: 1, scale_1: 1.0e-4, scale_2: 1.0e-3}
  - {kind: force_torque, contact: right_foot, link: RLEG_LINK5, frame: RLEG_SOLE, bus: sensors, node: 2, scale_1: 0.1, scale_2: 0.01}
  - {kind: force_torque, contact: left_foot, link: LLEG_LINK5, frame: LLEG_SOLE, bus: sensors, node: 3, scale_1: 0.1, scale_2: 0.01}
  - {kind: force_torque, contact: right_hand, link: RARM_LINK5, frame: RARM_PALM, bus: sensors, node: 4, scale_1: 0.1, scale_2: 0.01}
  - {kind: force_torque, contact: left_hand, link: LARM_LINK5, frame: LARM_PALM, bus: sensors, node: 5, scale_1: 0.1, scale_2: 0.01}
