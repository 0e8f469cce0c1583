#!/usr/bin/env bash
# `mcpc run` as a program: the plan streamed through the reference sampler to the mock robot, open
# loop (--controller off) or replanned by the preview controller (--controller preview), judged
# from the run.json and run.csv it writes.
#   run_command.sh MODE MCPC CONFIG_DIR WORK_DIR
#   weight-shift-inproc  plans the weight shift and runs it with the bridge in the process (CI)
#   weight-shift-hrp2sim the same plan (from weight-shift-inproc) through the CAN layer and its
#                        simulated drives
#   weight-shift-preview the weight shift in closed loop (CI): the preview controller replans from
#                        the measured state; every accepted window written out and verified
#   refusals             an unknown --controller, a bad --push, neither scenario nor plan
#   walk-dds, kick       long (MCPC_LONG_TESTS=1): the walk over DDS to `mcpc bridge`, the kick
set -euo pipefail
mode="$1"
mcpc="$2"
config_dir="$3"
work="$4"
export CYCLONEDDS_URI="file://$config_dir/dds/loopback.xml"
mkdir -p "$work"

long_only() {
  if [ "${MCPC_LONG_TESTS:-0}" != "1" ]; then
    echo "skipped: set MCPC_LONG_TESTS=1"
    exit 77
  fi
}

# check.py DIR: the properties every run must have; extra checks by name.
check() {
  /usr/bin/python3 - "$@" <<'PY'
import csv, json, math, sys
directory, checks = sys.argv[1], sys.argv[2:]
r = json.load(open(directory + "/run.json"))
print(json.dumps({k: v for k, v in r.items() if k not in ("bridge_final_status",)}, indent=1))
for key in ("completed", "fell", "stream_gaps", "max_tracking_error_rad", "max_contact_slip_m",
            "max_base_estimate_error_m", "contact_mismatches", "deadline_misses", "replans"):
    assert key in r, "run.json has no " + key
assert r["completed"] is True, "the run did not complete"
base = r["fell"] is not None  # a backend without a base state: falls are not measured
if "base" in checks:
    assert base, "no base state: " + r.get("fall_note", "")
assert r["fell"] is not True, "the robot fell: " + r.get("fall_reason", "")
# A stream gap is a servo period without a fresh reference. On a real-time kernel a run has none;
# these paravirtualised 2-core machines hold a SCHED_FIFO thread off its CPU now and then (docs/
# deployment.md), so a run may lose a few periods: at most 0.5 % of the stream (one in 200), and
# the bridge continues a missed reference along its velocity (docs/bridge.md).
periods = r["sampler"]["cycles"] + r["sampler"]["skipped_periods"]
assert r["stream_gaps"] <= max(1, periods // 200), "stream gaps: %d of %d periods" % (
    r["stream_gaps"], periods)
if "preview" in checks:
    assert r["controller"] == "preview"
    replans = r["replans"]
    accepted = [x for x in replans if x["accepted"]]
    for x in replans:
        for key in ("t_s", "solve_ms", "iterations", "status", "worst_margin", "accepted"):
            assert key in x, "a replan without " + key
    assert accepted, "no replan accepted: " + json.dumps(replans[:5])
    assert all(x.get("verified") is True for x in accepted), "an accepted window failed verify"
    assert r["windows"]["failing"] == 0 and r["windows"]["verified"] == len(accepted)
    status = r["controller_status"]
    assert status["accepted"] == len(accepted)
    assert status["cycles"] == len(replans)
    print("preview: %d replans, %d accepted, %d failed, %d refused, %d deadline misses" % (
        len(replans), len(accepted), status["failed"], status["refused"],
        status["deadline_misses"]))
else:
    assert r["replans"] == [], "replans without a controller"
    assert r["controller"] == "off"
assert 0.0 < r["max_tracking_error_rad"] < 0.2, r["max_tracking_error_rad"]
rows = list(csv.DictReader(open(directory + "/run.csv")))
names = rows[0].keys()
for prefix in ("q_", "cmd_", "q_measured_", "fplan_", "fmeas_", "mismatch_") + (
        ("base_x", "base_true_x") if base else ()):
    assert any(n.startswith(prefix) for n in names), "run.csv has no " + prefix + " column"
t = [float(x["t_s"]) for x in rows]
assert t[0] < 0.0 and t[-1] >= r["motion_duration_s"], (t[0], t[-1])
# The commanded joints are the plan's once the blend is over.
joint = next(n[2:] for n in names if n.startswith("q_") and not n.startswith("q_measured_"))
inside = [x for x in rows if float(x["t_s"]) >= 0.0]
assert all(float(x["q_" + joint]) == float(x["cmd_" + joint]) for x in inside)
# The planned feet carry the robot: at rest at the end the measured normal forces sum to its
# weight as the plan has it (the planned ones), within 10 %.
if base:
    last = rows[-1]
    measured = sum(float(last[n]) for n in names if n.startswith("fmeas_") and n.endswith("_z")
                   and not math.isnan(float(last[n])))
    planned = sum(float(last[n]) for n in names if n.startswith("fplan_"))
    assert abs(measured - planned) < 0.1 * planned, "normal forces at the end: measured %.1f N, " \
        "planned %.1f N" % (measured, planned)
# The kick's hand carries force on its table while its plan says it should: where the plan gives it
# at least 50 N, the measured normal force is at least half the planned one in most periods.
if "hand" in checks:
    pressing = [x for x in inside if float(x["fplan_right_hand_z"]) >= 50.0]
    assert len(pressing) > 50, "the plan never presses the hand"
    held = [x for x in pressing
            if float(x["fmeas_right_hand_z"]) >= 0.5 * float(x["fplan_right_hand_z"])]
    assert len(held) >= 0.8 * len(pressing), "the hand carried its force in %d of %d periods" % (
        len(held), len(pressing))
    print("hand on the table: %d of %d pressing periods carry half the planned force or more" % (
        len(held), len(pressing)))
if "dds" in checks:
    assert r["mode"] == "dds", r["mode"]
    assert r.get("bridge_final_status") is not None, "no final status from `mcpc bridge`"
if "estimate" in checks and r["max_base_estimate_error_m"] is not None:
    assert r["max_base_estimate_error_m"] < 0.02, r["max_base_estimate_error_m"]
print("run checked:", directory)
PY
}

# attempt DIR CHECK... -- COMMAND...: runs the command (its output also in DIR.log), then checks
# DIR. These paravirtualised machines sometimes hold a SCHED_FIFO thread off its CPU for tens of
# milliseconds (docs/deployment.md): when a run fails and its bridge logged such a stall (references
# that never arrived, a watchdog hold, a stale drive state), it runs once more and says so. A run that fails without a
# logged stall, or fails twice, fails the test.
attempt() {
  local dir="$1"
  shift
  local checks=()
  while [ "$1" != "--" ]; do
    checks+=("$1")
    shift
  done
  shift
  local try status checked
  for try in 1 2; do
    rm -rf "$dir"
    set +e
    "$@" 2>&1 | tee "$dir.log"
    status=${PIPESTATUS[0]}
    (check "$dir" "${checks[@]}")
    checked=$?
    set -e
    if [ "$status" -eq 0 ] && [ "$checked" -eq 0 ]; then return 0; fi
    if [ "$try" -eq 1 ] &&
      grep -qE "sequence gap|watchdog: no reference|returned stale_state" "$dir.log"; then
      echo "run_command.sh: the run failed after a scheduling stall its bridge logged; once more"
      continue
    fi
    return 1
  done
}

case "$mode" in
  weight-shift-inproc)
    attempt "$work/weight_shift" base -- \
      "$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --backend mock --inproc \
      --controller off --no-plots -o "$work/weight_shift"
    test -f "$work/weight_shift/plan.json"
    ;;
  weight-shift-hrp2sim)
    attempt "$work/weight_shift_hrp2sim" -- \
      "$mcpc" run --plan "$work/weight_shift/plan.json" --backend hrp2-sim --inproc \
      --controller off --no-plots -o "$work/weight_shift_hrp2sim"
    ;;
  weight-shift-preview)
    attempt "$work/weight_shift_preview" base preview -- \
      "$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --backend mock --inproc \
      --controller preview --lookahead 0.8 --replan-deadline 0.7 \
      --windows "$work/weight_shift_preview/windows" --no-plots \
      -o "$work/weight_shift_preview"
    # (δ 0.8 s, a 0.7 s deadline: room for a loaded machine; the defaults are 0.5 and 0.4.)
    # Every accepted window, as written, passes `mcpc verify` on its own.
    for window in "$work/weight_shift_preview/windows"/*.json; do
      "$mcpc" verify "$window" >/dev/null
    done
    ;;
  refusals)
    set +e
    out=$("$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --controller mpc -o "$work/x" 2>&1)
    status=$?
    set -e
    echo "$out"
    [ "$status" -ne 0 ] && grep -q "controller" <<<"$out"
    set +e
    out=$("$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --push 150@x -o "$work/x" 2>&1)
    status=$?
    set -e
    echo "$out"
    [ "$status" -ne 0 ] && grep -q "expected N@T" <<<"$out"
    set +e
    out=$("$mcpc" run -o "$work/x" 2>&1)
    status=$?
    set -e
    echo "$out"
    [ "$status" -eq 2 ] && grep -q "SCENARIO.yaml" <<<"$out"
    # (Through a file: grep -q stops reading at its match, and the help's writer would get SIGPIPE.)
    "$mcpc" run --help >"$work/run_help.txt"
    grep -q "replans every --replan-period" "$work/run_help.txt"
    ;;
  walk-dds)
    long_only
    rm -rf "$work/walk"
    "$mcpc" run "$config_dir/scenarios/walk_4_steps.yaml" --backend mock --controller off \
      --no-plots -o "$work/walk"
    check "$work/walk" dds estimate base
    ;;
  kick)
    long_only
    rm -rf "$work/kick"
    "$mcpc" run "$config_dir/scenarios/kick_hand_on_table.yaml" --backend mock --inproc \
      --controller off --no-plots -o "$work/kick"
    check "$work/kick" base hand
    ;;
  *)
    echo "unknown mode $mode" >&2
    exit 2
    ;;
esac
