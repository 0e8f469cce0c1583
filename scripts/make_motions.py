#!/usr/bin/env python3
"""Writes the motions of config/motions/ (format: hardware/include/mcpc/hardware/motion.hpp).

half_sitting_hold.csv  10 s holding half-sitting (every joint's q column, constant).
slow_squat.csv         8 s: 1 s hold, a 6 s squat (knees +0.5 rad and back, hips and ankles
                       -0.25 rad each so the soles stay parallel to the floor), 1 s hold.
arm_wave.csv           10 s: the right arm rises in front (shoulder pitch to -1.9 rad), the elbow
                       waves three times at 1 Hz (faded in and out), and the arm comes back down.
Every trajectory is a cosine blend or a sine, so its velocity is exact and continuous; all
stay within the joint limits and velocity limits of config/hardware/hrp2.yaml.
"""
import math
import os

JOINTS = ([f"RLEG_JOINT{i}" for i in range(6)] + [f"LLEG_JOINT{i}" for i in range(6)] +
          ["CHEST_JOINT0", "CHEST_JOINT1", "HEAD_JOINT0", "HEAD_JOINT1"] +
          [f"RARM_JOINT{i}" for i in range(7)] + [f"LARM_JOINT{i}" for i in range(7)])
LEG = [0.0, 0.0, -0.453786, 0.872665, -0.418879, 0.0]
ARM_R = [0.261799, -0.17453, 0.0, -0.523599, 0.0, 0.0, 0.1]
ARM_L = [0.261799, 0.17453, 0.0, -0.523599, 0.0, 0.0, 0.1]
HALF_SITTING = dict(zip(JOINTS, LEG + LEG + [0.0] * 4 + ARM_R + ARM_L))
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config", "motions")


def blend(t, t0, t1):
    """Cosine blend 0 -> 1 over [t0, t1] and its time derivative."""
    if t <= t0:
        return 0.0, 0.0
    if t >= t1:
        return 1.0, 0.0
    s = (t - t0) / (t1 - t0)
    return 0.5 - 0.5 * math.cos(math.pi * s), 0.5 * math.pi * math.sin(math.pi * s) / (t1 - t0)


def write(name, comment, duration, rate, columns):
    """columns: list of (header, f(t)) pairs."""
    path = os.path.join(OUT, name)
    with open(path, "w") as out:
        for line in comment.strip().splitlines():
            out.write(f"# {line}\n")
        out.write(",".join(["t_s"] + [h for h, _ in columns]) + "\n")
        n = int(round(duration * rate))
        for k in range(n + 1):
            t = k / rate
            out.write(",".join([f"{t:.4f}"] + [f"{f(t):.6f}" for _, f in columns]) + "\n")
    print("wrote", os.path.relpath(path))


def main():
    os.makedirs(OUT, exist_ok=True)
    write("half_sitting_hold.csv",
          "Hold half-sitting for 10 s. Written by scripts/make_motions.py.", 10.0, 2,
          [(f"q_{j}", (lambda t, q=HALF_SITTING[j]: q)) for j in JOINTS])

    depth = 0.5

    def squat_profile(t):
        """0 -> 1 over [1, 4] s and back to 0 over [4, 7] s, with its derivative."""
        if t < 4.0:
            return blend(t, 1.0, 4.0)
        s, ds = blend(t, 4.0, 7.0)
        return 1.0 - s, -ds

    columns = []
    for side in ("RLEG", "LLEG"):
        for i, share in ((2, -0.5), (3, 1.0), (4, -0.5)):
            j = f"{side}_JOINT{i}"
            q0 = HALF_SITTING[j]
            columns.append((f"q_{j}", lambda t, q0=q0, a=share * depth: q0 + a * squat_profile(t)[0]))
            columns.append((f"v_{j}", lambda t, a=share * depth: a * squat_profile(t)[1]))
    write("slow_squat.csv",
          "Slow squat: knees +0.5 rad and back over 6 s, hips and ankles -0.25 rad each.\n"
          "Written by scripts/make_motions.py.", 8.0, 50, columns)

    def shoulder(t):
        up, dup = blend(t, 0.5, 2.5)
        down, ddown = blend(t, 6.5, 8.5)
        return up - down, dup - ddown

    def elbow(t):
        """Three 1 Hz waves of 0.35 rad, faded in and out over 0.5 s so the velocity is
        continuous."""
        if t < 3.0 or t > 6.0:
            return 0.0, 0.0
        w = 2.0 * math.pi * 1.0
        fade_in, dfade_in = blend(t, 3.0, 3.5)
        fade_out, dfade_out = blend(t, 5.5, 6.0)
        env, denv = fade_in - fade_out, dfade_in - dfade_out
        wave, dwave = math.sin(w * (t - 3.0)), w * math.cos(w * (t - 3.0))
        return 0.35 * env * wave, 0.35 * (denv * wave + env * dwave)

    j0, j1, j3 = "RARM_JOINT0", "RARM_JOINT1", "RARM_JOINT3"
    q0, q1, q3 = HALF_SITTING[j0], HALF_SITTING[j1], HALF_SITTING[j3]
    columns = [
        (f"q_{j0}", lambda t: q0 + (-1.9 - q0) * shoulder(t)[0]),
        (f"v_{j0}", lambda t: (-1.9 - q0) * shoulder(t)[1]),
        (f"q_{j1}", lambda t: q1 + (-0.5 - q1) * shoulder(t)[0]),
        (f"v_{j1}", lambda t: (-0.5 - q1) * shoulder(t)[1]),
        (f"q_{j3}", lambda t: q3 + (-1.0 - q3) * shoulder(t)[0] + elbow(t)[0]),
        (f"v_{j3}", lambda t: (-1.0 - q3) * shoulder(t)[1] + elbow(t)[1]),
    ]
    write("arm_wave.csv",
          "Arm wave: the right arm rises in front, the elbow waves 3 times at 1 Hz, the arm\n"
          "comes down. Written by scripts/make_motions.py.", 10.0, 50, columns)


if __name__ == "__main__":
    main()
