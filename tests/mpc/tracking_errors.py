#!/usr/bin/env python3
"""The mock robot's joint tracking errors, from an `mcpc run` directory's run.csv (docs/run.md).

Usage: tests/mpc/tracking_errors.py RUN_DIR [RUN_DIR ...] [--json]

Per joint group (the name's prefix before _JOINT: RLEG, LLEG, CHEST, HEAD, RARM, LARM, ...), over
the rows in which the plan is streamed (stage 2):
  position error  e_k = q_measured_k - cmd_{k-1}: the newest measured angle against the reference
                  it answers to (the reference the bridge applied the period before; run.json's
                  max_tracking_error_rad is max |e_k|);
  velocity error  (e_k - e_{k-1}) / dt: the measured angles' velocity minus the commanded one,
                  both by first differences over the servo period dt;
  against the plan e'_k = q_measured_k - q_k: the measured angle against the plan at the row's
                  own time (what a controller sees when it compares the newest state with the
                  plan at the sampler's time: one period of the plan's motion more).
The rows of the run's stream gaps (run.json's count; each found as the largest jump of every
joint's error at once) are left out with their neighbours. Prints RMS, 99th and 99.9th
percentile and max of |error| per group."""
import csv
import json
import math
import sys


def percentile(values, f):
    if not values:
        return 0.0
    v = sorted(values)
    x = f * (len(v) - 1)
    i = int(math.floor(x))
    j = min(i + 1, len(v) - 1)
    return v[i] + (x - i) * (v[j] - v[i])


def group_of(joint):
    return joint.split("_JOINT")[0] if "_JOINT" in joint else joint


def main(argv):
    as_json = "--json" in argv
    dirs = [a for a in argv if a != "--json"]
    if not dirs:
        sys.stderr.write(__doc__)
        return 2
    errors = {}  # (kind, group) -> list of |error|
    moving = set()
    skipped_rows = []
    for d in dirs:
        with open(d.rstrip("/") + "/run.csv", newline="") as f:
            rows = [r for r in csv.DictReader(f)]
        with open(d.rstrip("/") + "/run.json") as f:
            gaps = int(json.load(f).get("stream_gaps", 0))
        if not rows:
            raise SystemExit(f"{d}/run.csv has no rows")
        joints = [k[len("q_measured_"):] for k in rows[0] if k.startswith("q_measured_")]
        if not joints:
            raise SystemExit(f"{d}/run.csv has no q_measured_ columns")
        # Per streamed row k (stage 2, after another stage-2 row): e_k per joint.
        samples = []  # (row, e, plan error, dt)
        for k in range(1, len(rows)):
            r, prev = rows[k], rows[k - 1]
            if r["stage"] != "2" or prev["stage"] != "2":
                continue
            e, pe = {}, {}
            for j in joints:
                qm = float(r["q_measured_" + j])
                if math.isnan(qm):
                    continue
                e[j] = qm - float(prev["cmd_" + j])
                pe[j] = qm - float(r["q_" + j])
                if abs(float(r["q_" + j]) - float(prev["q_" + j])) > 1e-9:
                    moving.add(j)
            samples.append((k, e, pe, float(r["t_s"]) - float(prev["t_s"])))
        # A stream gap (run.json's stream_gaps: a servo period without a fresh reference) makes
        # the measured angles answer to the reference before cmd_{k-1}: every joint's e jumps at
        # once, and back a period later. The `gaps` rows with the largest sum of |e_k - e_{k-1}|
        # are left out with the rows before and after them (their velocities too).
        jumps = []
        for i in range(1, len(samples)):
            a, b = samples[i - 1], samples[i]
            if b[0] != a[0] + 1:
                continue
            jumps.append((sum(abs(b[1][j] - a[1].get(j, b[1][j])) for j in b[1]), b[0]))
        excluded = {row + d for _, row in sorted(jumps, reverse=True)[:gaps] for d in (-1, 0, 1)
                    if 0 <= row + d < len(rows)}
        skipped_rows.extend(f"{d}: t = {rows[k]['t_s']}" for k in sorted(excluded))
        previous = None
        for k, e, pe, dt in samples:
            if k in excluded:
                previous = None
                continue
            for j in e:
                g = group_of(j)
                errors.setdefault(("position", g), []).append(abs(e[j]))
                errors.setdefault(("plan", g), []).append(abs(pe[j]))
                if previous is not None and previous[0] == k - 1 and j in previous[1] and dt > 0:
                    errors.setdefault(("velocity", g), []).append(abs(e[j] - previous[1][j]) / dt)
            previous = (k, e)
    out = {}
    for (kind, g), v in sorted(errors.items()):
        rms = math.sqrt(sum(x * x for x in v) / len(v))
        out.setdefault(kind, {})[g] = {
            "rms": rms, "p99": percentile(v, 0.99), "p999": percentile(v, 0.999),
            "max": max(v), "samples": len(v)}
    out["moving_joints"] = sorted(moving)
    out["left_out_stream_gap_rows"] = skipped_rows
    if as_json:
        print(json.dumps(out, indent=2))
        return 0
    units = {"position": "rad", "velocity": "rad/s", "plan": "rad"}
    for kind in ("position", "velocity", "plan"):
        print(f"{kind} error ({units[kind]}):")
        for g, s in out.get(kind, {}).items():
            print(f"  {g:8s} rms {s['rms']:.5f}  p99 {s['p99']:.5f}  p99.9 {s['p999']:.5f}"
                  f"  max {s['max']:.5f}  ({s['samples']} samples)")
    print("left out (stream gaps):", ", ".join(out["left_out_stream_gap_rows"]) or "none")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
