#!/usr/bin/env python3
"""Generate the mcpc HRP-2-class robot model: hrp2.urdf and hrp2.yaml.

This is an APPROXIMATION of the Kawada/AIST HRP-2. The real dynamic model is proprietary and is
not used here. Everything below comes from public figures or is an explicit assumption:

Public figures (docs/architecture.md, "The robot"; config/robots/hrp2/README.md)
  * Kaneko et al., ICRA 2004: 30 degrees of freedom, about 1.54 m tall, about 58 kg.
  * Joint names and order of the stack-of-tasks software (sot-hrp2, hrp2_14/robot.py.in):
    RLEG_JOINT0-5, LLEG_JOINT0-5, CHEST_JOINT0-1, HEAD_JOINT0-1, RARM_JOINT0-6, LARM_JOINT0-6.
  * Half-sitting posture (same file) and waist height 0.6487 m in half-sitting.

Assumptions (ours, chosen to be plausible for a 1.54 m / 58 kg humanoid)
  * Frames: x forward, y left, z up at zero posture; every joint frame is parallel to BODY at zero
    posture (all joint rpy are 0), so joint axes are unit x, y or z. Left side = mirror of the right
    side in the x-z plane: the same axes, so roll (x) and yaw (z) angles mirror with a sign change
    and pitch (y) angles do not (this is what the half-sitting values of the two arms show).
  * Legs: hip yaw axis 0.06 m to the side of BODY, hip roll/pitch a further 0.035 m out (so the
    0.14 m wide soles of the two feet do not overlap at zero posture: feet at y = +-0.095 m); all
    hip axes at the height of the BODY origin. Thigh 0.30 m, shank 0.30 m, ankle pitch and roll
    axes intersect. The ankle-to-sole height is SOLVED so that in half-sitting the BODY origin is
    0.6487 m above the sole plane:  h_ankle = 0.6487 - L_thigh cos(q2) - L_shank cos(q2 + q3)
    (= 0.104998 m). In half-sitting q2 + q3 + q4 = 0, so the sole is flat.
  * Torso, arms, head: lengths chosen for a total height of 1.54 m at zero posture (sole to the top
    of the head sphere), shoulders 0.22 m to the side, upper arm and forearm 0.25 m each.
  * Masses: a budget that sums to 58.5 kg (legs 9.1 kg each, arms 5.55 kg each, waist 8 kg,
    chest with backpack, batteries and computers 18.8 kg, head 2.4 kg), placed so that the
    half-sitting centre of mass is about 0.8 m above the soles (our assumption for a 1.54 m robot
    carrying its batteries and computers in the chest) and above the sole centres. Inertias are
    those of solid boxes, cylinders or spheres of plausible size about the centre of mass, so they
    are positive definite and satisfy the triangle inequality by construction.
  * Joint limits, efforts and velocities: plausible HRP-2-class values, not the real robot's.
  * Collision shapes are primitives only. urdfdom 3 has no capsule element: capsules are written as
    <cylinder> whose `length` is the distance between the two hemisphere centres and whose `radius`
    is the capsule radius; hrp2.yaml lists the links whose cylinder is a capsule (`capsules:`).
  * Contact frames are massless links (no <inertial>) attached by fixed joints.
  * Servo gains, for an explicit 1 kHz PD loop (torque from the last measured state). Two sets:
    `servo_gains` assume an ASSUMED reflected rotor inertia (`armature:` in hrp2.yaml, rotor
    inertia x reduction ratio^2) that the simulator adds to each joint; `servo_gains_no_armature`
    suit the bare URDF inertias. For each joint, I = 1 / (M^-1)_ii is its effective inertia with
    every other joint and the free-flyer base free (M at half-sitting, plus the armature for the
    first set); kp = min(kp_nominal, I (0.15 / dt)^2) and kd = 2 sqrt(kp I) (critical damping).
    Checked once by hand in MuJoCo 2.2 (not part of this script): the first set holds
    half-sitting on a floor under gravity with PD alone and stays stable with up to two samples
    of extra delay; the second set is stable with up to one sample of extra delay but is too
    soft at the ankles to stand without a balance controller.

Regenerate (deterministic: the same input always writes byte-identical files):
    python3 config/robots/hrp2/generate_hrp2.py          # writes hrp2.urdf and hrp2.yaml
    python3 config/robots/hrp2/generate_hrp2.py --check  # parses hrp2.urdf and prints figures
Only the Python standard library is used.
"""

import math
import os
import sys
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))

# ----------------------------------------------------------------------------------------------
# Public figures
# ----------------------------------------------------------------------------------------------
WAIST_HEIGHT_HALF_SITTING_M = 0.6487
HALF_SITTING_LEG = [0.0, 0.0, -0.453786, 0.872665, -0.418879, 0.0]
HALF_SITTING_RARM = [0.261799, -0.17453, 0.0, -0.523599, 0.0, 0.0, 0.1]
HALF_SITTING_LARM = [0.261799, 0.17453, 0.0, -0.523599, 0.0, 0.0, 0.1]

# ----------------------------------------------------------------------------------------------
# Geometry (metres)
# ----------------------------------------------------------------------------------------------
HIP_YAW_Y = 0.06          # BODY -> hip yaw axis, lateral
HIP_ROLL_Y = 0.035        # hip yaw -> hip roll/pitch, further lateral
THIGH_L = 0.30            # hip pitch -> knee
SHANK_L = 0.30            # knee -> ankle
# Solved length: ankle axes -> sole plane, from the half-sitting waist height.
ANKLE_TO_SOLE = (WAIST_HEIGHT_HALF_SITTING_M
                 - THIGH_L * math.cos(HALF_SITTING_LEG[2])
                 - SHANK_L * math.cos(HALF_SITTING_LEG[2] + HALF_SITTING_LEG[3]))
ANKLE_TO_SOLE = round(ANKLE_TO_SOLE, 6)
SOLE_X = 0.23             # sole length
SOLE_Y = 0.14             # sole width
SOLE_CENTRE_X = 0.0       # sole centre straight below the ankle axes
FOOT_BOX_H = 0.04         # foot collision box height (bottom face on the sole plane)
ANKLE_BLOCK_X = 0.10      # ankle block on the foot: sole plate to above the ankle axes
ANKLE_BLOCK_Y = 0.08
ANKLE_BLOCK_TOP = 0.015   # above the ankle axes
THIGH_R = 0.055           # capsule radii (collision), hip to knee and knee to ankle
SHANK_R = 0.05

CHEST_YAW_Z = 0.13        # BODY -> chest yaw
CHEST_PITCH_Z = 0.12      # chest yaw -> chest pitch (BODY z 0.25)
NECK_Z = 0.37             # chest pitch -> head yaw/pitch (BODY z 0.62)
HEAD_SPHERE_Z = 0.10      # head pitch -> head sphere centre
HEAD_RADIUS = 0.115       # top of head at BODY z 0.835 -> 1.54 m standing
SHOULDER_Y = 0.22
SHOULDER_Z = 0.30         # chest pitch -> shoulder
UPPER_ARM_L = 0.25
FOREARM_L = 0.25
PALM_Z = 0.12             # wrist -> palm contact point (end of the hand box)
FINGER_X = 0.035          # wrist -> gripper joint
UPPER_ARM_R = 0.045       # capsule radii (collision), shoulder to elbow and elbow to wrist
FOREARM_R = 0.04
HAND_X = 0.08             # hand box: wrist side to the palm point, holding the gripper joint
HAND_Y = 0.08
HAND_CENTRE_X = 0.01
HAND_TOP = 0.005          # above the wrist axes
CHEST_COLUMN_R = 0.06     # torso column capsule (chest yaw link)
CHEST_BOX_TOP = 0.36      # chest box from the chest pitch axis up to just below the neck
SELF_COLLISION_SAFETY_M = 0.01  # default self-collision safety distance (robot YAML)
FINGER_Z = 0.04

# Seat pad under the rear of the waist, and the seat contact surface on its bottom face.
SEAT_CENTRE = (-0.11, 0.0, -0.10)
SEAT_HALF = (0.04, 0.09)

DT_S = 0.001              # servo period the gains are designed for
OMEGA_MAX_DT = 0.15


# ----------------------------------------------------------------------------------------------
# Inertia helpers (about the centre of mass, link-frame axes)
# ----------------------------------------------------------------------------------------------
def box_inertia(m, sx, sy, sz):
    return (m * (sy * sy + sz * sz) / 12.0, m * (sx * sx + sz * sz) / 12.0,
            m * (sx * sx + sy * sy) / 12.0)


def cylinder_z_inertia(m, r, h):
    ixx = m * (3.0 * r * r + h * h) / 12.0
    return (ixx, ixx, 0.5 * m * r * r)


def sphere_inertia(m, r):
    i = 0.4 * m * r * r
    return (i, i, i)


# ----------------------------------------------------------------------------------------------
# Model description
# ----------------------------------------------------------------------------------------------
class Link:
    def __init__(self, name, mass=None, com=(0.0, 0.0, 0.0), inertia=None):
        self.name = name
        self.mass = mass
        self.com = com
        self.inertia = inertia  # (ixx, iyy, izz), principal axes = link axes
        self.collisions = []    # (kind, origin xyz, dims)


class Joint:
    def __init__(self, name, jtype, parent, child, xyz, axis=None, limit=None):
        self.name = name
        self.type = jtype
        self.parent = parent
        self.child = child
        self.xyz = xyz
        self.axis = axis
        self.limit = limit      # (lower, upper, effort, velocity)


AX = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}

links = []
joints = []
capsules = []
frames = []  # (frame link name, parent link, xyz)


def add_link(link):
    links.append(link)
    return link


def add_revolute(name, parent, child, xyz, axis, limit):
    joints.append(Joint(name, "revolute", parent, child, xyz, AX[axis], limit))


def add_frame(name, parent, xyz):
    links.append(Link(name))
    joints.append(Joint(name + "_FIXED", "fixed", parent, name, xyz))
    frames.append((name, parent, xyz))


def mirror_limit(limit, axis):
    """Left-side limit from the right-side one: roll and yaw angles change sign."""
    lo, hi, eff, vel = limit
    if axis in ("x", "z"):
        return (-hi, -lo, eff, vel)
    return limit


def mirror_y(v):
    return (v[0], -v[1], v[2])


# --- waist ------------------------------------------------------------------------------------
body = add_link(Link("BODY", 8.0, (-0.01, 0.0, 0.04), box_inertia(8.0, 0.20, 0.26, 0.20)))
body.collisions.append(("box", (-0.01, 0.0, 0.05), (0.20, 0.26, 0.16)))
body.collisions.append(("box", (SEAT_CENTRE[0], 0.0, -0.065), (0.09, 0.20, 0.07)))

# --- legs -------------------------------------------------------------------------------------
# (joint axis, right-side limit (lower, upper, effort N m, velocity rad/s))
LEG_JOINTS = [
    ("z", (-0.785, 0.524, 100.0, 4.0)),   # hip yaw
    ("x", (-0.611, 0.367, 200.0, 4.0)),   # hip roll (negative = outward for the right leg)
    ("y", (-2.182, 0.733, 200.0, 4.0)),   # hip pitch (negative = flexion)
    ("y", (0.0, 2.618, 200.0, 4.0)),      # knee
    ("y", (-1.309, 0.733, 160.0, 4.0)),   # ankle pitch
    ("x", (-0.349, 0.611, 100.0, 4.0)),   # ankle roll
]


def build_leg(prefix, side):
    s = 1.0 if side == "R" else -1.0  # right leg is at negative y
    names = [f"{prefix}_LINK{i}" for i in range(6)]
    specs = [
        (1.0, (0.0, 0.0, 0.03), box_inertia(1.0, 0.10, 0.08, 0.08)),
        (0.8, (0.0, 0.0, 0.0), box_inertia(0.8, 0.08, 0.10, 0.08)),
        (3.5, (0.0, 0.0, -0.12), cylinder_z_inertia(3.5, 0.06, THIGH_L)),
        (2.0, (0.0, 0.0, -0.13), cylinder_z_inertia(2.0, 0.05, SHANK_L)),
        (0.8, (0.0, 0.0, 0.0), box_inertia(0.8, 0.08, 0.08, 0.06)),
        (1.0, (SOLE_CENTRE_X, 0.0, -0.08), box_inertia(1.0, SOLE_X, SOLE_Y, 0.05)),
    ]
    for name, (m, com, inertia) in zip(names, specs):
        add_link(Link(name, m, com, inertia))
    lk = {l.name: l for l in links}
    # Thigh and shank: capsules from the joint to the child's joint, so that the hemispheres
    # meet at the knee and the robot has no gap there (the hip point is inside the thigh's).
    lk[names[2]].collisions.append(("cylinder", (0.0, 0.0, -0.5 * THIGH_L), (THIGH_R, THIGH_L)))
    lk[names[3]].collisions.append(("cylinder", (0.0, 0.0, -0.5 * SHANK_L), (SHANK_R, SHANK_L)))
    lk[names[5]].collisions.append(
        ("box", (SOLE_CENTRE_X, 0.0, -ANKLE_TO_SOLE + 0.5 * FOOT_BOX_H),
         (SOLE_X, SOLE_Y, FOOT_BOX_H)))
    # The ankle block joins the sole plate to the ankle axes (which it contains).
    lk[names[5]].collisions.append(
        ("box", (0.0, 0.0, 0.5 * (ANKLE_BLOCK_TOP - ANKLE_TO_SOLE + FOOT_BOX_H)),
         (ANKLE_BLOCK_X, ANKLE_BLOCK_Y, ANKLE_BLOCK_TOP + ANKLE_TO_SOLE - FOOT_BOX_H)))
    capsules.extend([names[2], names[3]])
    offsets = [(0.0, -s * HIP_YAW_Y, 0.0), (0.0, -s * HIP_ROLL_Y, 0.0), (0.0, 0.0, 0.0),
               (0.0, 0.0, -THIGH_L), (0.0, 0.0, -SHANK_L), (0.0, 0.0, 0.0)]
    parent = "BODY"
    for i, ((axis, limit), xyz) in enumerate(zip(LEG_JOINTS, offsets)):
        lim = limit if side == "R" else mirror_limit(limit, axis)
        add_revolute(f"{prefix}_JOINT{i}", parent, names[i], xyz, axis, lim)
        parent = names[i]
    foot = names[5]
    z = -ANKLE_TO_SOLE
    hx, hy = 0.5 * SOLE_X, 0.5 * SOLE_Y
    add_frame(f"{prefix}_SOLE", foot, (SOLE_CENTRE_X, 0.0, z))
    add_frame(f"{prefix}_SOLE_FR", foot, (SOLE_CENTRE_X + hx, -hy, z))
    add_frame(f"{prefix}_SOLE_FL", foot, (SOLE_CENTRE_X + hx, hy, z))
    add_frame(f"{prefix}_SOLE_RR", foot, (SOLE_CENTRE_X - hx, -hy, z))
    add_frame(f"{prefix}_SOLE_RL", foot, (SOLE_CENTRE_X - hx, hy, z))


build_leg("RLEG", "R")
build_leg("LLEG", "L")

# --- chest and head ---------------------------------------------------------------------------
chest0 = add_link(Link("CHEST_LINK0", 1.0, (0.0, 0.0, 0.06),
                      cylinder_z_inertia(1.0, 0.05, CHEST_PITCH_Z)))
# The torso column between the waist box and the chest box: chest yaw to chest pitch.
chest0.collisions.append(
    ("cylinder", (0.0, 0.0, 0.5 * CHEST_PITCH_Z), (CHEST_COLUMN_R, CHEST_PITCH_Z)))
capsules.append("CHEST_LINK0")
chest = add_link(Link("CHEST_LINK1", 17.8, (-0.01, 0.0, 0.18),
                      box_inertia(17.8, 0.26, 0.30, 0.36)))
chest.collisions.append(("box", (-0.03, 0.0, 0.5 * CHEST_BOX_TOP), (0.26, 0.30, CHEST_BOX_TOP)))
add_revolute("CHEST_JOINT0", "BODY", "CHEST_LINK0", (0.0, 0.0, CHEST_YAW_Z), "z",
             (-0.785, 0.785, 150.0, 4.0))
add_revolute("CHEST_JOINT1", "CHEST_LINK0", "CHEST_LINK1", (0.0, 0.0, CHEST_PITCH_Z), "y",
             (-0.087, 1.047, 150.0, 4.0))
add_link(Link("HEAD_LINK0", 0.4, (0.0, 0.0, 0.02), box_inertia(0.4, 0.05, 0.05, 0.05)))
head = add_link(Link("HEAD_LINK1", 2.0, (0.01, 0.0, 0.09), sphere_inertia(2.0, 0.10)))
head.collisions.append(("sphere", (0.01, 0.0, HEAD_SPHERE_Z), (HEAD_RADIUS,)))
add_revolute("HEAD_JOINT0", "CHEST_LINK1", "HEAD_LINK0", (0.0, 0.0, NECK_Z), "z",
             (-0.785, 0.785, 10.0, 6.0))
add_revolute("HEAD_JOINT1", "HEAD_LINK0", "HEAD_LINK1", (0.0, 0.0, 0.0), "y",
             (-0.524, 0.785, 10.0, 6.0))

# --- arms -------------------------------------------------------------------------------------
ARM_JOINTS = [
    ("y", (-3.142, 1.047, 80.0, 5.0)),    # shoulder pitch (negative = arm forward/up)
    ("x", (-1.658, 0.157, 80.0, 5.0)),    # shoulder roll (negative = outward for the right arm)
    ("z", (-1.605, 1.605, 50.0, 5.0)),    # shoulder yaw
    ("y", (-2.398, 0.035, 60.0, 5.0)),    # elbow (negative = flexion)
    ("z", (-1.605, 1.605, 20.0, 5.0)),    # wrist yaw
    ("y", (-1.396, 1.396, 20.0, 5.0)),    # wrist pitch
    ("y", (-0.500, 0.300, 10.0, 3.0)),    # gripper (positive = close)
]


def build_arm(prefix, side):
    s = 1.0 if side == "R" else -1.0
    names = [f"{prefix}_LINK{i}" for i in range(7)]
    specs = [
        (0.8, (0.0, 0.0, 0.0), box_inertia(0.8, 0.08, 0.08, 0.08)),
        (0.9, (0.0, 0.0, -0.02), box_inertia(0.9, 0.08, 0.08, 0.08)),
        (1.6, (0.0, 0.0, -0.10), cylinder_z_inertia(1.6, 0.045, UPPER_ARM_L)),
        (1.0, (0.0, 0.0, -0.11), cylinder_z_inertia(1.0, 0.04, FOREARM_L)),
        (0.5, (0.0, 0.0, 0.0), box_inertia(0.5, 0.06, 0.06, 0.06)),
        (0.6, (0.0, 0.0, -0.06), box_inertia(0.6, 0.05, 0.08, 0.10)),
        (0.15, (0.0, 0.0, -0.04), box_inertia(0.15, 0.02, 0.03, 0.08)),
    ]
    for name, (m, com, inertia) in zip(names, specs):
        add_link(Link(name, m, com, inertia))
    lk = {l.name: l for l in links}
    # Upper arm and forearm: capsules from the joint to the child's joint (shoulder to elbow,
    # elbow to wrist). The hand box runs from just above the wrist axes to the palm point and
    # holds the gripper joint.
    lk[names[2]].collisions.append(
        ("cylinder", (0.0, 0.0, -0.5 * UPPER_ARM_L), (UPPER_ARM_R, UPPER_ARM_L)))
    lk[names[3]].collisions.append(
        ("cylinder", (0.0, 0.0, -0.5 * FOREARM_L), (FOREARM_R, FOREARM_L)))
    lk[names[5]].collisions.append(
        ("box", (HAND_CENTRE_X, 0.0, 0.5 * (HAND_TOP - PALM_Z)),
         (HAND_X, HAND_Y, HAND_TOP + PALM_Z)))
    lk[names[6]].collisions.append(("box", (0.0, 0.0, -0.04), (0.02, 0.03, 0.08)))
    capsules.extend([names[2], names[3]])
    offsets = [(0.0, -s * SHOULDER_Y, SHOULDER_Z), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
               (0.0, 0.0, -UPPER_ARM_L), (0.0, 0.0, -FOREARM_L), (0.0, 0.0, 0.0),
               (FINGER_X, 0.0, -FINGER_Z)]
    parents = ["CHEST_LINK1"] + names[:4] + [names[4], names[5]]
    for i, ((axis, limit), xyz) in enumerate(zip(ARM_JOINTS, offsets)):
        lim = limit if side == "R" else mirror_limit(limit, axis)
        add_revolute(f"{prefix}_JOINT{i}", parents[i], names[i], xyz, axis, lim)
    add_frame(f"{prefix}_PALM", names[5], (0.0, 0.0, -PALM_Z))


build_arm("RARM", "R")
build_arm("LARM", "L")

# --- seat contact surface under the waist ------------------------------------------------------
sx, sy, sz = SEAT_CENTRE
hx, hy = SEAT_HALF
add_frame("BODY_SEAT", "BODY", (sx, sy, sz))
add_frame("BODY_SEAT_FR", "BODY", (sx + hx, -hy, sz))
add_frame("BODY_SEAT_FL", "BODY", (sx + hx, hy, sz))
add_frame("BODY_SEAT_RR", "BODY", (sx - hx, -hy, sz))
add_frame("BODY_SEAT_RL", "BODY", (sx - hx, hy, sz))

JOINT_ORDER = ([f"RLEG_JOINT{i}" for i in range(6)] + [f"LLEG_JOINT{i}" for i in range(6)]
               + ["CHEST_JOINT0", "CHEST_JOINT1", "HEAD_JOINT0", "HEAD_JOINT1"]
               + [f"RARM_JOINT{i}" for i in range(7)] + [f"LARM_JOINT{i}" for i in range(7)])
HALF_SITTING = dict(zip(JOINT_ORDER, HALF_SITTING_LEG + HALF_SITTING_LEG + [0.0] * 4
                        + HALF_SITTING_RARM + HALF_SITTING_LARM))


# ----------------------------------------------------------------------------------------------
# Small 3-vector / 3x3 algebra (standard library only)
# ----------------------------------------------------------------------------------------------
def rot(axis, q):
    c, s = math.cos(q), math.sin(q)
    x, y, z = axis
    t = 1.0 - c
    return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


IDENTITY = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def forward_kinematics(joint_list, root, q):
    """World poses {link: (R, p)} with the root at the origin; joint_list entries are dicts
    {name, type, parent, child, xyz, axis}; q maps revolute joint names to angles."""
    poses = {root: (IDENTITY, [0.0, 0.0, 0.0])}
    pending = list(joint_list)
    while pending:
        rest = []
        for j in pending:
            if j["parent"] not in poses:
                rest.append(j)
                continue
            r_parent, p_parent = poses[j["parent"]]
            p = add(p_parent, matvec(r_parent, j["xyz"]))
            r = r_parent
            if j["type"] == "revolute":
                r = matmul(r_parent, rot(j["axis"], q.get(j["name"], 0.0)))
            poses[j["child"]] = (r, p)
        if len(rest) == len(pending):
            raise RuntimeError("kinematic tree is not connected to " + root)
        pending = rest
    return poses


def joint_dicts():
    return [dict(name=j.name, type=j.type, parent=j.parent, child=j.child, xyz=list(j.xyz),
                 axis=list(j.axis) if j.axis else None) for j in joints]


# ----------------------------------------------------------------------------------------------
# Servo gains from subtree inertia about each joint axis
# ----------------------------------------------------------------------------------------------
KP_NOMINAL = {"LEG": [3000.0, 5000.0, 5000.0, 5000.0, 4000.0, 3000.0],
              "CHEST": [3000.0, 3000.0], "HEAD": [200.0, 200.0],
              "ARM": [1500.0, 1500.0, 800.0, 800.0, 200.0, 200.0, 20.0]}


def sig3(x):
    if x == 0.0:
        return 0.0
    return float(f"{x:.3g}")


def mass_matrix(jd, q, floating):
    """Joint-space inertia matrix M(q) at the configuration q (BODY at the world origin), with the
    revolute joints in joint_order, preceded by 6 free-flyer coordinates (translation x y z, then
    rotation about the world x y z axes through the BODY origin) if floating. Each coordinate k has
    a unit twist S_k = (w_k, v_k) (angular velocity, velocity of the point at the world origin)
    moving its subtree; h_k is the momentum of that subtree (linear, and angular about the world
    origin) and M[j][k] = w_j . L_k + v_j . p_k for j = k or j an ancestor of k."""
    poses = forward_kinematics(jd, "BODY", q)
    link_by_name = {l.name: l for l in links}
    by_child = {j["child"]: j for j in jd}
    children = {}
    for j in jd:
        children.setdefault(j["parent"], []).append(j["child"])

    def subtree(link):
        out = [link]
        for c in children.get(link, []):
            out.extend(subtree(c))
        return out

    def ancestors(link):
        out = []
        while link in by_child:
            j = by_child[link]
            if j["type"] == "revolute":
                out.append(j["name"])
            link = j["parent"]
        return out

    base = ["BASE_TX", "BASE_TY", "BASE_TZ", "BASE_RX", "BASE_RY", "BASE_RZ"] if floating else []
    twist, moved, above = {}, {}, {}
    for k, name in enumerate(base):
        e = [1.0 if i == k % 3 else 0.0 for i in range(3)]
        twist[name] = ([0.0, 0.0, 0.0], e) if k < 3 else (e, [0.0, 0.0, 0.0])
        moved[name] = subtree("BODY")
        above[name] = base[:k + 1]
    for j in jd:
        if j["type"] == "revolute":
            r_j, p_j = poses[j["child"]]
            a_w = matvec(r_j, j["axis"])
            twist[j["name"]] = (a_w, cross(p_j, a_w))
            moved[j["name"]] = subtree(j["child"])
            above[j["name"]] = base + ancestors(j["child"])
    coords = base + JOINT_ORDER
    index = {n: k for k, n in enumerate(coords)}
    n = len(coords)
    m_jk = [[0.0] * n for _ in range(n)]
    for name_k in coords:
        w_k, v_k = twist[name_k]
        lin = [0.0, 0.0, 0.0]
        ang = [0.0, 0.0, 0.0]
        for lname in moved[name_k]:
            l = link_by_name[lname]
            if l.mass is None:
                continue
            r_l, p_l = poses[lname]
            c = add(p_l, matvec(r_l, l.com))
            v_c = add(v_k, cross(w_k, c))
            w_local = [dot([r_l[0][i], r_l[1][i], r_l[2][i]], w_k) for i in range(3)]
            i_w = matvec(r_l, [l.inertia[i] * w_local[i] for i in range(3)])
            lin = add(lin, [l.mass * x for x in v_c])
            ang = add(ang, add(i_w, cross(c, [l.mass * x for x in v_c])))
        for name_j in above[name_k]:
            w_j, v_j = twist[name_j]
            value = dot(w_j, ang) + dot(v_j, lin)
            m_jk[index[name_j]][index[name_k]] = value
            m_jk[index[name_k]][index[name_j]] = value
    return m_jk


def inverse(a):
    """Gauss-Jordan inverse with partial pivoting (a is small, dense, well conditioned)."""
    n = len(a)
    m = [row[:] + [1.0 if i == k else 0.0 for k in range(n)] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        m[col], m[piv] = m[piv], m[col]
        p = m[col][col]
        m[col] = [x / p for x in m[col]]
        for r in range(n):
            if r != col and m[r][col] != 0.0:
                f = m[r][col]
                m[r] = [x - f * y for x, y in zip(m[r], m[col])]
    return [row[n:] for row in m]


def max_eigenvalue(minv, k_diag, iterations=400):
    """Largest eigenvalue of M^-1 diag(k) (real and positive: similar to a symmetric positive
    definite matrix), by power iteration from a fixed start (deterministic)."""
    n = len(k_diag)
    x = [1.0] * n
    lam = 0.0
    for _ in range(iterations):
        y = [sum(minv[i][j] * k_diag[j] * x[j] for j in range(n)) for i in range(n)]
        lam = math.sqrt(sum(v * v for v in y)) / math.sqrt(sum(v * v for v in x))
        norm = max(abs(v) for v in y)
        x = [v / norm for v in y]
    return lam


# Assumed reflected rotor inertia (armature) per joint, kg m^2: rotor inertia times the square of
# the reduction ratio (e.g. 1.3e-5 kg m^2 x 200^2 = 0.5 for a leg pitch joint). Not public data.
ARMATURE = {"LEG": [0.2, 0.5, 0.5, 0.5, 0.3, 0.3], "CHEST": [0.5, 0.5], "HEAD": [0.02, 0.02],
            "ARM": [0.2, 0.2, 0.1, 0.1, 0.02, 0.02, 0.005]}


def group_value(table, name):
    idx = int(name[-1])
    if "LEG" in name:
        return table["LEG"][idx]
    if "ARM" in name:
        return table["ARM"][idx]
    return table[name.split("_")[0]][idx]


def armature(name):
    return group_value(ARMATURE, name)


def servo_gains(with_armature):
    """PD gains for an explicit servo loop of period DT_S. Per joint, the effective inertia
    I_eff = 1 / (M^-1)_ii (every other joint and the free-flyer base free, half-sitting; M
    includes the armature if asked) sets kp = min(nominal, I_eff (OMEGA_MAX_DT / DT_S)^2) and
    kd = 2 sqrt(kp I_eff). Returns the gains, I_eff and the coupled figures
    sqrt(lambda_max(M^-1 Kp)) dt and lambda_max(M^-1 Kd) dt."""
    jd = joint_dicts()
    m_full = mass_matrix(jd, HALF_SITTING, floating=True)
    nb = len(m_full) - len(JOINT_ORDER)
    if with_armature:
        for k, name in enumerate(JOINT_ORDER):
            m_full[nb + k][nb + k] += armature(name)
    minv_full = inverse(m_full)
    minv = [row[nb:] for row in minv_full[nb:]]  # joint block of M^-1 (free base)
    omega_max = OMEGA_MAX_DT / DT_S
    gains = {}
    inertia_eff = {}
    for k, name in enumerate(JOINT_ORDER):
        i_eff = 1.0 / minv[k][k]
        kp = sig3(min(group_value(KP_NOMINAL, name), i_eff * omega_max ** 2))
        kd = sig3(2.0 * math.sqrt(kp * i_eff))
        gains[name] = (kp, kd)
        inertia_eff[name] = i_eff
    kp_diag = [gains[n][0] for n in JOINT_ORDER]
    kd_diag = [gains[n][1] for n in JOINT_ORDER]
    coupled = (math.sqrt(max_eigenvalue(minv, kp_diag)) * DT_S,
               max_eigenvalue(minv, kd_diag) * DT_S)
    return gains, inertia_eff, coupled


# ----------------------------------------------------------------------------------------------
# Writers
# ----------------------------------------------------------------------------------------------
def fmt(x):
    s = f"{x:.6g}"
    return "0" if s == "-0" else s


def vec(v):
    return " ".join(fmt(x) for x in v)


def geometry_xml(kind, dims):
    if kind == "box":
        return f'<box size="{vec(dims)}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{fmt(dims[0])}" length="{fmt(dims[1])}"/>'
    return f'<sphere radius="{fmt(dims[0])}"/>'


def write_urdf(path):
    out = []
    w = out.append
    w('<?xml version="1.0"?>')
    w("<!-- mcpc HRP-2-class robot: an APPROXIMATION of Kawada/AIST HRP-2 from public figures")
    w("     (30 DoF, about 1.54 m and 58 kg; stack-of-tasks joint names and order). The real")
    w("     HRP-2 model is proprietary and was not used. GENERATED by generate_hrp2.py: do not")
    w("     edit by hand. Cylinders on links listed under `capsules:` in hrp2.yaml are capsules")
    w("     (length = distance between hemisphere centres). Links without <inertial> are")
    w("     massless contact frames on fixed joints. -->")
    w('<robot name="hrp2">')
    joint_by_child = {j.child: j for j in joints}
    for l in links:
        if l.mass is None:
            continue
        w(f'  <link name="{l.name}">')
        w("    <inertial>")
        w(f'      <origin xyz="{vec(l.com)}" rpy="0 0 0"/>')
        w(f'      <mass value="{fmt(l.mass)}"/>')
        ixx, iyy, izz = l.inertia
        w(f'      <inertia ixx="{fmt(ixx)}" ixy="0" ixz="0" iyy="{fmt(iyy)}" iyz="0" '
          f'izz="{fmt(izz)}"/>')
        w("    </inertial>")
        for tag in ("visual", "collision"):
            for kind, xyz, dims in l.collisions:
                w(f"    <{tag}>")
                w(f'      <origin xyz="{vec(xyz)}" rpy="0 0 0"/>')
                w(f"      <geometry>{geometry_xml(kind, dims)}</geometry>")
                w(f"    </{tag}>")
        w("  </link>")
        j = joint_by_child.get(l.name)
        if j is not None:
            lo, hi, eff, vel = j.limit
            w(f'  <joint name="{j.name}" type="revolute">')
            w(f'    <parent link="{j.parent}"/>')
            w(f'    <child link="{j.child}"/>')
            w(f'    <origin xyz="{vec(j.xyz)}" rpy="0 0 0"/>')
            w(f'    <axis xyz="{vec(j.axis)}"/>')
            w(f'    <limit lower="{fmt(lo)}" upper="{fmt(hi)}" effort="{fmt(eff)}" '
              f'velocity="{fmt(vel)}"/>')
            w("  </joint>")
    w("  <!-- contact frames: massless links on fixed joints -->")
    for name, parent, xyz in frames:
        w(f'  <link name="{name}"/>')
        w(f'  <joint name="{name}_FIXED" type="fixed">')
        w(f'    <parent link="{parent}"/>')
        w(f'    <child link="{name}"/>')
        w(f'    <origin xyz="{vec(xyz)}" rpy="0 0 0"/>')
        w("  </joint>")
    w("</robot>")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")


def write_yaml(path):
    total_mass = sum(l.mass for l in links if l.mass is not None)
    out = []
    w = out.append
    w("# mcpc HRP-2-class robot: an APPROXIMATION of Kawada/AIST HRP-2 from public figures.")
    w("# GENERATED by generate_hrp2.py (see its header for sources and assumptions); do not edit")
    w("# by hand. Units: SI (m, kg, rad, N m, rad/s).")
    w("robot: hrp2")
    w("urdf: hrp2.urdf            # relative to this file")
    w("base: floating             # BODY becomes a free-flyer root")
    w("root_link: BODY")
    w(f"total_mass: {fmt(total_mass)}          # sum of URDF link masses, kg (informative)")
    w("")
    w("# Generalised-coordinate order used everywhere (stack-of-tasks order). urdfdom orders a")
    w("# link's children by joint name, so do not rely on the URDF tree traversal for this order.")
    w("joint_order:")
    for n in JOINT_ORDER:
        w(f"  - {n}")
    w("")
    w("# Half-sitting posture (sot-hrp2), rad.")
    w("half_sitting:")
    for n in JOINT_ORDER:
        w(f"  {n}: {fmt(HALF_SITTING[n])}")
    w("# Pose of BODY in the world in half-sitting, with the sole plane at z = 0.")
    w("half_sitting_base:")
    w(f"  position: [0.0, 0.0, {fmt(WAIST_HEIGHT_HALF_SITTING_M)}]")
    w("  rpy: [0.0, 0.0, 0.0]")
    w("")
    w("# Per-joint overrides of the URDF <limit> values (examples; keys lower upper velocity")
    w("# effort). Anything not given keeps the URDF value.")
    w("limits_override:")
    w("  RLEG_JOINT3: {lower: 0.0, upper: 2.618, velocity: 4.0, effort: 160.0}")
    w("  LLEG_JOINT3: {lower: 0.0, upper: 2.618, velocity: 4.0, effort: 160.0}")
    w("  HEAD_JOINT1: {lower: -0.436, upper: 0.698}")
    w("")
    w("# Contact surfaces. `link` is the URDF link the frames are fixed to (frames merge into it);")
    w("# `frame` is the surface centre; `points` are frame names (polygon corners for planar")
    w("# contacts, ordered FR FL RL RR = counter-clockwise seen from above). Every frame has the")
    w("# orientation of its link. Planar contacts: the normal is +z of the frame (the environment")
    w("# pushes up on the sole and on the seat). Point contacts: the normal is the environment")
    w("# surface's. friction is the Coulomb coefficient mu.")
    w("contacts:")
    contacts = [
        ("right_foot", "RLEG_LINK5", "RLEG_SOLE", "RLEG_SOLE", "planar", 0.7),
        ("left_foot", "LLEG_LINK5", "LLEG_SOLE", "LLEG_SOLE", "planar", 0.7),
        ("right_hand", "RARM_LINK5", "RARM_PALM", None, "point", 0.5),
        ("left_hand", "LARM_LINK5", "LARM_PALM", None, "point", 0.5),
        ("seat", "BODY", "BODY_SEAT", "BODY_SEAT", "planar", 0.5),
    ]
    for name, link, frame, corners, ctype, mu in contacts:
        pts = ([f"{corners}_{c}" for c in ("FR", "FL", "RL", "RR")] if corners else [frame])
        w(f"  - name: {name}")
        w(f"    link: {link}")
        w(f"    frame: {frame}")
        w(f"    points: [{', '.join(pts)}]")
        w(f"    type: {ctype}")
        w(f"    friction: {fmt(mu)}")
    w(f"# Sole: {fmt(SOLE_X)} x {fmt(SOLE_Y)} m, centre {fmt(SOLE_CENTRE_X)} m ahead of the ankle,")
    w(f"# {fmt(ANKLE_TO_SOLE)} m below it. Seat: {fmt(2 * SEAT_HALF[0])} x "
      f"{fmt(2 * SEAT_HALF[1])} m, centre {vec(SEAT_CENTRE)} in BODY.")
    w("")
    w("# Links whose <cylinder> collision is a capsule: the same radius, `length` = distance")
    w("# between the two hemisphere centres (segment along the link's z axis, centred on the")
    w("# collision origin). All other cylinders, boxes and spheres are what they say.")
    w("capsules:")
    for n in capsules:
        w(f"  - {n}")
    w("")
    w("# Collision pairs to skip in self-collision checks, besides links joined by one joint")
    w("# (parent and child). These always overlap or touch, whatever the posture, because the")
    w("# links meet at a co-located multi-axis joint: the thigh capsule's hemisphere sits on the")
    w("# 3-DoF hip inside the waist box; the head sphere on the neck against the chest box; the")
    w("# shank's hemisphere inside the ankle block of the 2-DoF ankle; the forearm's inside the")
    w("# hand box of the 2-DoF wrist, and within 1 cm of the gripper that the hand box holds.")
    w("# The other co-located links of the hips (LINK0, LINK1),")
    w("# shoulders (LINK0, LINK1), wrists and ankles (LINK4) carry no primitives.")
    w("self_collision_exclude:")
    w("  - [CHEST_LINK1, HEAD_LINK1]")
    for side in ("RLEG", "LLEG"):
        w(f"  - [BODY, {side}_LINK2]")
    for side in ("RLEG", "LLEG"):
        w(f"  - [{side}_LINK3, {side}_LINK5]")
    for side in ("RARM", "LARM"):
        w(f"  - [{side}_LINK3, {side}_LINK5]")
        w(f"  - [{side}_LINK3, {side}_LINK6]")
    w("")
    w("# Distance (m) every self-collision pair not excluded above keeps at least; scenarios may")
    w("# ask for more. In half-sitting every such pair is farther apart than this.")
    w(f"self_collision_safety_distance: {fmt(SELF_COLLISION_SAFETY_M)}")
    w("")
    w(f"# PD servo gains (kp N m/rad, kd N m s/rad) for a {fmt(1.0 / DT_S)} Hz explicit PD loop")
    w("# (torque = kp (q_ref - q) + kd (dq_ref - dq), computed from the last measured state). With")
    w("# I = 1 / (M^-1)_ii, the effective inertia of the joint when every other joint and the")
    w("# floating base are free (M at half-sitting; comment, kg m^2):")
    w(f"# kp = min(nominal, I w^2) with w dt = {fmt(OMEGA_MAX_DT)}, and kd = 2 sqrt(kp I)")
    w("# (critical damping).")
    w("#")
    w("# Reflected rotor inertia (armature, kg m^2) that a simulator should add to each joint")
    w("# (MuJoCo: joint `armature`). ASSUMED values (rotor inertia x reduction ratio^2), not")
    w("# public data.")
    w("armature:")
    for n in JOINT_ORDER:
        w(f"  {n}: {fmt(armature(n))}")
    for key, with_arm, text in (
            ("servo_gains", True, "with the armature above added to M (use these when the simulator"
             " models armature)"),
            ("servo_gains_no_armature", False, "for the bare URDF inertias (no armature): stable"
             " but soft, e.g. too soft\n# at the ankles to hold half-sitting against gravity"
             " without a balance controller")):
        gains, inertia_eff, coupled = servo_gains(with_arm)
        w("")
        w(f"# Gains {text}.")
        w("# Coupled check (joint block of M^-1):")
        w(f"# sqrt(lambda_max(M^-1 Kp)) dt = {coupled[0]:.3f}, "
          f"lambda_max(M^-1 Kd) dt = {coupled[1]:.3f}.")
        w(f"{key}:")
        for n in JOINT_ORDER:
            kp, kd = gains[n]
            w(f"  {n}: {{kp: {fmt(kp)}, kd: {fmt(kd)}}}  # I = {inertia_eff[n]:.3g}")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")


# ----------------------------------------------------------------------------------------------
# Independent check: parse the written URDF and print the figures
# ----------------------------------------------------------------------------------------------
def parse_vec(text, default="0 0 0"):
    return [float(x) for x in (text if text is not None else default).split()]


def check(urdf_path):
    root = ET.parse(urdf_path).getroot()
    masses, coms = {}, {}
    for l in root.findall("link"):
        inertial = l.find("inertial")
        if inertial is None:
            continue
        i = inertial.find("inertia")
        ixx, iyy, izz = (float(i.get(k)) for k in ("ixx", "iyy", "izz"))
        assert min(ixx, iyy, izz) > 0 and ixx + iyy >= izz and iyy + izz >= ixx \
            and izz + ixx >= iyy, l.get("name")
        masses[l.get("name")] = float(inertial.find("mass").get("value"))
        coms[l.get("name")] = parse_vec(inertial.find("origin").get("xyz"))
    jl = []
    for j in root.findall("joint"):
        o = j.find("origin")
        a = j.find("axis")
        jl.append(dict(name=j.get("name"), type=j.get("type"), parent=j.find("parent").get("link"),
                       child=j.find("child").get("link"), xyz=parse_vec(o.get("xyz")),
                       axis=parse_vec(a.get("xyz")) if a is not None else None))
    revolute = [j["name"] for j in jl if j["type"] == "revolute"]
    print(f"links with mass: {len(masses)}, revolute joints: {len(revolute)}, "
          f"fixed frames: {sum(j['type'] == 'fixed' for j in jl)}")
    print("joint order in file matches joint_order:", revolute == JOINT_ORDER)
    print(f"total mass: {sum(masses.values()):.4f} kg")
    poses0 = forward_kinematics(jl, "BODY", {})
    z_top = poses0["HEAD_LINK1"][1][2] + HEAD_SPHERE_Z + HEAD_RADIUS
    z_sole0 = poses0["RLEG_SOLE"][1][2]
    print(f"zero posture: sole z {z_sole0:.6f}, head top z {z_top:.6f} -> height "
          f"{z_top - z_sole0:.6f} m")
    poses = forward_kinematics(jl, "BODY", HALF_SITTING)
    for foot in ("RLEG_SOLE", "LLEG_SOLE"):
        r, p = poses[foot]
        tilt = math.degrees(math.asin(min(1.0, math.hypot(r[0][2], r[1][2]))))
        corners = [poses[f"{foot}_{c}"][1][2] for c in ("FR", "FL", "RR", "RL")]
        print(f"half-sitting {foot}: position in BODY [{p[0]:.6f}, {p[1]:.6f}, {p[2]:.6f}], "
              f"tilt {tilt:.2e} deg, corner z spread {max(corners) - min(corners):.2e} m")
    m_total = sum(masses.values())
    com = [0.0, 0.0, 0.0]
    for name, m in masses.items():
        r, p = poses[name]
        c = add(p, matvec(r, coms[name]))
        com = [com[i] + m * c[i] / m_total for i in range(3)]
    sole = [0.5 * (poses["RLEG_SOLE"][1][i] + poses["LLEG_SOLE"][1][i]) for i in range(3)]
    print(f"half-sitting CoM in BODY [{com[0]:.4f}, {com[1]:.4f}, {com[2]:.4f}]; "
          f"CoM height above soles {com[2] - sole[2]:.4f} m; CoM x - sole centre x "
          f"{com[0] - sole[0]:.4f} m")
    palms = [[round(x, 4) for x in poses[f][1]] for f in ("RARM_PALM", "LARM_PALM")]
    print(f"half-sitting seat z in BODY {poses['BODY_SEAT'][1][2]:.4f}; palms in BODY "
          f"{palms[0]} {palms[1]}")


def main():
    urdf_path = os.path.join(HERE, "hrp2.urdf")
    if "--check" in sys.argv[1:]:
        check(urdf_path)
        return
    write_urdf(urdf_path)
    write_yaml(os.path.join(HERE, "hrp2.yaml"))
    print(f"wrote {urdf_path} and hrp2.yaml (ankle-to-sole {ANKLE_TO_SOLE} m)")


if __name__ == "__main__":
    main()
