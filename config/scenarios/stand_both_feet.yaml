# Stand on both feet: the smallest problem, for CI plumbing — one phase, both feet at their
# half-sitting poses, legs only (chest, head and arms locked at half-sitting: 12 joints + base).
# From rest to rest in one stance, the optimum is to stand still for the shortest duration
# allowed; it exercises every constraint family except the swing and the transitions.
# Schema: docs/scenarios.md.
name: stand_both_feet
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
phases:
  - placements: [right_foot_0, left_foot_0]
    duration: {min: 0.5, max: 1.5, initial: 1.0}
# The cost's Gauss–Newton Hessian: far fewer iterations than L-BFGS on a stance (docs/planner.md).
hessian: gauss-newton
