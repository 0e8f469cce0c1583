# Walk four steps on flat ground: double and single support alternate (DS SS DS SS DS SS DS SS
# DS, 9 phases). The right foot steps first to 0.15 m ahead, then the left to 0.30 m, the right
# to 0.45 m, and the left closes beside it at 0.45 m: steps of 0.15 m between consecutive feet.
# Each stay of a foot is one placement, kept across the phases it spans (left_foot_0 spans the
# first double support, the right foot's swing and the second double support).
#
# Legs only: the chest, the head and both arms are locked at half-sitting (no arm swing), so the
# free coordinates are the 12 leg joints and the 6 of the floating base. Feet start at their
# half-sitting poses (computed with the model: soles at x = 0.00949 m, y = ±0.095 m, z = 0).
# Schema: docs/scenarios.md.
name: walk_4_steps
robot: ../robots/hrp2/hrp2.yaml
initial_posture: half_sitting
locked_joints: [CHEST_JOINT0, CHEST_JOINT1, HEAD_JOINT0, HEAD_JOINT1,
                RARM_JOINT0, RARM_JOINT1, RARM_JOINT2, RARM_JOINT3, RARM_JOINT4, RARM_JOINT5,
                RARM_JOINT6,
                LARM_JOINT0, LARM_JOINT1, LARM_JOINT2, LARM_JOINT3, LARM_JOINT4, LARM_JOINT5,
                LARM_JOINT6]
contacts: [right_foot, left_foot]
environment:
  - {name: floor, type: plane}
placements:
  - {name: right_foot_0, body: right_foot, position: [0.00949, -0.095, 0.0]}
  - {name: left_foot_0, body: left_foot, position: [0.00949, 0.095, 0.0]}
  - {name: right_foot_1, body: right_foot, position: [0.15949, -0.095, 0.0]}
  - {name: left_foot_1, body: left_foot, position: [0.30949, 0.095, 0.0]}
  - {name: right_foot_2, body: right_foot, position: [0.45949, -0.095, 0.0]}
  - {name: left_foot_2, body: left_foot, position: [0.45949, 0.095, 0.0]}
phases:
  - placements: [right_foot_0, left_foot_0]  # DS: the weight moves to the left foot
    duration: {min: 0.3, max: 2.0, initial: 0.8}
  - placements: [left_foot_0]                # SS: step 1, right foot to 0.15 m
    duration: {min: 0.5, max: 1.5, initial: 0.8}
  - placements: [right_foot_1, left_foot_0]  # DS
    duration: {min: 0.2, max: 1.5, initial: 0.5}
  - placements: [right_foot_1]               # SS: step 2, left foot to 0.30 m
    duration: {min: 0.5, max: 1.5, initial: 0.8}
  - placements: [right_foot_1, left_foot_1]  # DS
    duration: {min: 0.2, max: 1.5, initial: 0.5}
  - placements: [left_foot_1]                # SS: step 3, right foot to 0.45 m
    duration: {min: 0.5, max: 1.5, initial: 0.8}
  - placements: [right_foot_2, left_foot_1]  # DS
    duration: {min: 0.2, max: 1.5, initial: 0.5}
  - placements: [right_foot_2]               # SS: step 4, left foot closes to 0.45 m
    duration: {min: 0.5, max: 1.5, initial: 0.8}
  - placements: [right_foot_2, left_foot_2]  # DS: to rest on both feet
    duration: {min: 0.3, max: 2.0, initial: 0.8}
swing_clearance: 0.03
# What a person would accept (docs/scenarios.md): the swinging foot at most 0.1 m above the floor
# (it rose to 0.92 m without a ceiling), the joints kept near half-sitting over the motion and
# pulled back to it at the end.
max_swing_height: 0.1
cost: {torque: 1.0e-2, jerk: 1.0e-5, time: 4, posture: 1.0e-3, final_posture: 1.0}
discretisation: taylor
taylor_order: 5
# The cost's Gauss–Newton Hessian: on this walk it stops at IPOPT's acceptable level (556
# iterations, eq. 6.1 cost 52.9) to the same cost in either summation order, where L-BFGS stalls at
# 79.0 and, with the sums reversed, at 108.4 (docs/convergence.md).
hessian: gauss-newton
