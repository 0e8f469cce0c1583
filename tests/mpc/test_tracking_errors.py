#!/usr/bin/env python3
"""Tests of tests/mpc/tracking_errors.py (the measurement behind mpc::mock_servo_errors).

test_tracking_errors.py SCRIPT [RUN_DIR]: on a synthetic run (known errors, one stream gap) the
figures are the known ones and the gap's rows are left out; with RUN_DIR (the CI's open-loop
weight shift on the mock) the script reads a real run and finds leg errors of the servos' size."""
import json
import math
import os
import subprocess
import sys
import tempfile


def run(script, *dirs):
    out = subprocess.run([sys.executable, script, *dirs, "--json"], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def synthetic(d):
    # Two joints; the plan ramps RLEG_JOINT3 at 1 rad/s, LARM_JOINT0 stays. The measured angle
    # answers to the reference one period before, RLEG_JOINT3's 0.002 rad off, LARM_JOINT0's by
    # 0.001 cos(0.3 k), except at one stream gap (row 50), where they answer to the reference two
    # periods before.
    dt = 0.005
    joints = ["RLEG_JOINT3", "LARM_JOINT0"]
    head = ["t_s", "stage"] + [f"{k}{j}" for k in ("q_", "cmd_", "q_measured_") for j in joints]
    lines = [",".join(head)]
    plan = lambda k: [1.0 * k * dt, 0.3]
    for k in range(100):
        q = plan(k)
        back = 2 if k == 50 else 1
        prev = plan(k - back) if k >= back else q
        measured = [prev[0] + 0.002, prev[1] + 0.001 * math.cos(0.3 * k)]
        lines.append(",".join(str(x) for x in [k * dt, 2] + q + q + measured))
    with open(os.path.join(d, "run.csv"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(d, "run.json"), "w") as f:
        json.dump({"stream_gaps": 1}, f)


def main(argv):
    script = argv[0]
    failures = []

    def check(cond, what):
        if not cond:
            failures.append(what)

    with tempfile.TemporaryDirectory() as d:
        synthetic(d)
        j = run(script, d)
        pos, vel = j["position"]["RLEG"], j["velocity"]["RLEG"]
        check(abs(pos["rms"] - 0.002) < 1e-9, f"position rms {pos['rms']} (0.002 expected)")
        check(abs(pos["max"] - 0.002) < 1e-9, f"position max {pos['max']}: the gap not left out")
        check(vel["max"] < 1e-6, f"velocity max {vel['max']} (0 expected)")
        arm = j["velocity"]["LARM"]["max"]
        check(0.04 < arm <= 0.001 * 0.3 / 0.005 + 1e-9, f"LARM velocity max {arm} (about 0.06)")
        check(len(j["left_out_stream_gap_rows"]) == 3, f"left out {j['left_out_stream_gap_rows']}")
        check(j["moving_joints"] == ["RLEG_JOINT3"], f"moving {j['moving_joints']}")
        # Against the plan at the row's time: one period of the ramp (0.005 rad) behind: 0.003.
        check(abs(j["plan"]["RLEG"]["max"] - 0.003) < 1e-9, f"plan max {j['plan']['RLEG']['max']}")
    if len(argv) > 1:
        j = run(script, argv[1])
        for g in ("RLEG", "LLEG"):
            rms = j["position"][g]["rms"]
            check(1e-5 < rms < 0.02, f"{g} position rms {rms} rad: not a servo's error")
            check(math.isfinite(j["velocity"][g]["max"]), f"{g} velocity max not finite")
    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
