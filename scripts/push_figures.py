#!/usr/bin/env python3
"""The largest push a walk survives, open loop and in closed loop (issue 26; docs/run.md).

    scripts/push_figures.py --plan DIR/plan.json [--solution DIR/solution.json]
        [--controllers off,preview] [--directions +x,+y] [--high 400] [--resolution 10]
        [--work DIR] [--dds] [--mcpc build/bin/mcpc] [--preview-args "--footstep-region 0.1"]
        [--json]

A first run streams the plan without a push (`mcpc run --plan ... --controller off`); its run.csv
gives the second single support (the second stretch of motion time in which exactly one contact
body of the scenario is active) and the push time T, its middle. Then, per controller and
direction, a bisection over N of `mcpc run --plan PLAN --controller C --push N@T:DIR` (0.1 s
pushes on the mock's base): N survives when the run completes and the robot does not fall. The
bisection keeps [survived, fell] and halves it until it is at most --resolution newtons wide; it
first checks that --high falls (or reports "> high"). A run that neither completes nor falls (the
robot stopped by its own safety, e.g. after a scheduling stall, docs/run.md) is run again once,
then counted as not survived; the figures say how many there were.

Prints one line per run and the four figures; --json prints them as one JSON object at the end.
Each run takes the settle (8 s), the blend (2 s), the motion and the hold in real time.
"""
import argparse
import csv
import json
import os
import subprocess
import sys


def second_single_support(run_dir):
    rows = list(csv.DictReader(open(os.path.join(run_dir, "run.csv"))))
    active = [n for n in rows[0].keys() if n.startswith("active_")]
    stretches, start = [], None
    for x in rows:
        t = float(x["t_s"])
        single = t >= 0.0 and int(float(x["stage"])) == 2 and sum(
            float(x[n]) > 0.5 for n in active) == 1
        if single and start is None:
            start = t
        if not single and start is not None:
            stretches.append((start, t))
            start = None
    if len(stretches) < 2:
        raise SystemExit("push_figures: the plan has %d single supports, not two" % len(stretches))
    return stretches[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--plan", required=True)
    parser.add_argument("--solution", default="")
    parser.add_argument("--controllers", default="off,preview")
    parser.add_argument("--directions", default="+x,+y")
    parser.add_argument("--high", type=float, default=400.0)
    parser.add_argument("--resolution", type=float, default=10.0)
    parser.add_argument("--work", default="push_figures")
    parser.add_argument("--dds", action="store_true", help="the bridge in its own process")
    parser.add_argument("--mcpc", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                       "bin", "mcpc"))
    parser.add_argument("--preview-args", default="",
                        help="more `mcpc run` options for the preview runs, e.g. "
                             "\"--footstep-region 0.1\"")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    counter = [0]

    def run(controller, push):
        counter[0] += 1
        out = os.path.join(args.work, "run_%03d" % counter[0])
        command = [args.mcpc, "run", "--plan", args.plan, "--backend", "mock", "--controller",
                   controller, "--no-plots", "--quiet", "-o", out]
        if not args.dds:
            command.append("--inproc")
        if controller == "preview" and args.solution:
            command += ["--solution", args.solution]
        if controller == "preview":
            command += args.preview_args.split()
        if push:
            command += ["--push", push]
        with open(out + ".log", "w") as log:
            subprocess.run(command, stdout=log, stderr=subprocess.STDOUT)
        try:
            r = json.load(open(os.path.join(out, "run.json")))
        except (OSError, ValueError):
            return out, None, None
        return out, r["completed"], r["fell"]

    if "--footstep-region" in args.preview_args and "off" in args.controllers.split(","):
        print("note: --footstep-region frees the footsteps of the preview runs' windows only")
    # The unpushed run, once more when the first one did not complete standing (a stall: the robot
    # side's step check stops the robot after a stream gap, docs/run.md).
    for attempt in range(2):
        reference, completed, fell = run("off", "")
        if completed and not fell:
            break
        print("the unpushed run did not complete standing (%s)%s" % (
            reference, "; once more" if attempt == 0 else ""))
    if not completed or fell:
        raise SystemExit("push_figures: the unpushed open-loop run did not complete standing (%s)"
                         % reference)
    begin, end = second_single_support(reference)
    t_push = round(0.5 * (begin + end), 3)
    print("second single support %.3f-%.3f s: pushes at %.3f s" % (begin, end, t_push))
    sys.stdout.flush()

    figures = {}
    for controller in args.controllers.split(","):
        for direction in args.directions.split(","):
            inconclusive = 0

            def survives(n):
                nonlocal inconclusive
                for attempt in range(2):
                    out, done, down = run(controller, "%g@%g:%s" % (n, t_push, direction))
                    verdict = (done is True and down is False) if done is not None else False
                    print("  %s %s %6.1f N: completed %s, fell %s -> %s (%s)" % (
                        controller, direction, n, done, down, "stands" if verdict else "falls",
                        out))
                    sys.stdout.flush()
                    if done or down:
                        return verdict
                    inconclusive += 1
                return False

            low, high = 0.0, args.high
            if survives(high):
                figures["%s %s" % (controller, direction)] = {
                    "largest_survived_n": None, "note": "survives %g N" % high,
                    "inconclusive_runs": inconclusive}
                continue
            while high - low > args.resolution:
                middle = 0.5 * (low + high)
                if survives(middle):
                    low = middle
                else:
                    high = middle
            figures["%s %s" % (controller, direction)] = {
                "largest_survived_n": low, "smallest_fell_n": high,
                "inconclusive_runs": inconclusive}
            print("%s %s: survives %.1f N, falls at %.1f N" % (controller, direction, low, high))
            sys.stdout.flush()
    result = {"push_time_s": t_push, "duration_s": 0.1, "figures": figures, "plan": args.plan,
              "preview_args": args.preview_args}
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
