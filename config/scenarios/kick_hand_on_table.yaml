# Kick with the right hand resting on a table (the paper's figure 9): a non-gaited sequence.
# HRP-2 stands on both feet in half-sitting, its right forearm raised (elbow at -1.3 rad, the palm
# over the table in front of it on its right); it puts its right hand on the table top, shifts
# onto the left foot and the hand, swings the right foot (the kick: it lifts by swing_clearance),
# puts it back where it was, and lifts the hand again.
#
#   phase 0: both feet                  phase 3: both feet + right hand (the foot is back)
#   phase 1: both feet + right hand     phase 4: both feet
#   phase 2: left foot + right hand (the right foot kicks)
#
# The hand is "on the table, wherever": κ = 0 in x, y and yaw (free, constant while it stays),
# κ = 1 in z (on the top, z = 0.70 m) and in roll and pitch (rpy = 0: the hand frame's z axis,
# along the forearm, is the table's normal +z, the hand pressing straight down). Its position is
# the initial guess: 0.16 m ahead and 0.09 m right of the right shoulder (which is at
# (0, −0.22, 1.199) in half-sitting); the wrist, 0.12 m above the palm point, is then 0.42 m from
# the shoulder, within the 0.50 m of the upper arm and forearm: the right arm alone reaches it
# with the legs, chest and base in half-sitting (checked with the model, tests/planner/
# test_scenario.cpp: KickHandTargetIsReachableFromHalfSitting).
# The palm starts at (0.256, −0.281, 0.775), over the table's top and 2.5 cm above its clearance
# there (0.75 m), so the hand never has to pass the table's side: swing-clearance rows are height
# bounds, not collisions (docs/planner.md). With the arm hanging in half-sitting the palm would be
# at (0.033, −0.319, 0.608), beside the table 9 cm below its top. The table's left side is at
# y = −0.24 m, clear of the right sole (y ≥ −0.165).
# The right foot's return is a new placement (right_foot_1): a placement covers one stay.
#
# The head and the left arm are locked at half-sitting; free: 12 leg joints, 2 chest joints and
# the 7 of the right arm (21 joints) and the floating base. Schema: docs/scenarios.md.
name: kick_hand_on_table
robot: ../robots/hrp2/hrp2.yaml
initial_posture:                 # half-sitting, the right forearm raised over the table
  RARM_JOINT3: -1.3
locked_joints: [HEAD_JOINT0, HEAD_JOINT1,
                LARM_JOINT0, LARM_JOINT1, LARM_JOINT2, LARM_JOINT3, LARM_JOINT4, LARM_JOINT5,
                LARM_JOINT6]
contacts: [right_foot, left_foot, right_hand]
environment:
  - {name: floor, type: plane}
  - {name: table, type: box, size: [0.52, 0.56, 0.70], position: [0.34, -0.52, 0.35]}
placements:
  - {name: right_foot_0, body: right_foot, position: [0.00949, -0.095, 0.0]}
  - {name: left_foot_0, body: left_foot, position: [0.00949, 0.095, 0.0]}
  - name: right_hand_on_table
    body: right_hand
    position: [0.16, -0.31, 0.70]
    rpy: [0, 0, 0]
    kappa: [0, 0, 1, 1, 1, 0]   # x, y, z, roll, pitch, yaw
    friction: 0.5
  - {name: right_foot_1, body: right_foot, position: [0.00949, -0.095, 0.0]}
phases:
  - placements: [right_foot_0, left_foot_0]
    duration: {min: 0.5, max: 2.0, initial: 1.0}
  - placements: [right_foot_0, left_foot_0, right_hand_on_table]
    duration: {min: 0.3, max: 2.0, initial: 0.8}
  - placements: [left_foot_0, right_hand_on_table]   # the kick
    duration: {min: 0.6, max: 2.0, initial: 1.0}
  - placements: [right_foot_1, left_foot_0, right_hand_on_table]
    duration: {min: 0.3, max: 2.0, initial: 0.8}
  - placements: [right_foot_1, left_foot_0]
    duration: {min: 0.5, max: 2.0, initial: 1.0}
swing_clearance: 0.05
# What a person would accept (docs/scenarios.md): the kicking foot at most 0.1 m above the floor
# (0.61 m without a ceiling), the hand at most 0.1 m above the table top or its start, and the
# motion pulled back to the initial posture at its end (the cost (6.1) alone ended with the arm
# raised overhead, palm at 1.71 m: an arm pointing up needs no shoulder torque).
max_swing_height: 0.1
cost: {torque: 1.0e-2, jerk: 1.0e-5, time: 4, posture: 1.0e-3, final_posture: 1.0}
discretisation: taylor
taylor_order: 5
