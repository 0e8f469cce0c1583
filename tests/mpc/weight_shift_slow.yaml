# The fault tests' weight shift (tests/mpc/run_command.sh fault-recover): config/scenarios/
# weight_shift.yaml with phases of at least 1.8 s instead of 0.8, so that a closed loop has room
# for a window, two faulted cycles (each runs to its deadline) and the recovery before the motion's
# end.
#
# Weight shift: HRP-2 stands in half-sitting on both feet, moves its weight onto the left foot and
# lifts the right foot (by swing_clearance) — a small problem for CI.
#
# Legs only: the chest, the head and both arms are locked at half-sitting, so the free coordinates
# are the 12 leg joints and the 6 of the floating base. Two phases, two placements. The feet's
# targets are their half-sitting poses (computed with the model: soles at x = 0.00949 m,
# y = ±0.095 m, z = 0, flat). Schema: docs/scenarios.md.
name: weight_shift_slow
robot: ../../config/robots/hrp2/hrp2.yaml
initial_posture: half_sitting
locked_joints: [CHEST_JOINT0, CHEST_JOINT1, HEAD_JOINT0, HEAD_JOINT1,
                RARM_JOINT0, RARM_JOINT1, RARM_JOINT2, RARM_JOINT3, RARM_JOINT4, RARM_JOINT5,
                RARM_JOINT6,
                LARM_JOINT0, LARM_JOINT1, LARM_JOINT2, LARM_JOINT3, LARM_JOINT4, LARM_JOINT5,
                LARM_JOINT6]
contacts: [right_foot, left_foot]
environment:
  - {name: floor, type: plane, position: [0, 0, 0]}
placements:
  - {name: right_foot_0, body: right_foot, position: [0.00949, -0.095, 0.0], rpy: [0, 0, 0]}
  - {name: left_foot_0, body: left_foot, position: [0.00949, 0.095, 0.0], rpy: [0, 0, 0]}
phases:
  - placements: [right_foot_0, left_foot_0]  # both feet: the weight moves to the left
    duration: {min: 1.8, max: 2.5, initial: 1.9}
  - placements: [left_foot_0]                # the right foot lifts
    duration: {min: 1.8, max: 2.5, initial: 1.9}
swing_clearance: 0.02
# What a person would accept (docs/scenarios.md): the lifted foot at most 0.1 m up, the joints
# near half-sitting over the motion and pulled back toward it at the end.
max_swing_height: 0.1
cost: {torque: 1.0e-2, jerk: 1.0e-5, time: 4, posture: 1.0e-3, final_posture: 1.0}
discretisation: taylor
taylor_order: 5
# The cost's Gauss–Newton Hessian: it needs fewer iterations than L-BFGS on this motion, and with
# the posture terms it also plans the force-capped variant (docs/planner.md, docs/convergence.md).
hessian: gauss-newton
