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
#   weight-shift-preview-own  the same with --solver own: the warm windows by the own
#                        interior-point loop, at least one of them accepted (CI)
#   refusals             an unknown --controller, a bad --push, neither scenario nor plan
#   fault-killed         (CI) the controller process (`mcpc run`, the weight shift in closed loop
#                        over DDS) killed mid-run: its bridge holds, then stops the robot, and
#                        receives nothing after the kill (its log and final status)
#   fault-all-replans    (CI) every replan made unsolvable (--inject-fault all-replans): the
#                        offline plan is played to its end at rest, run.json says so
#   fault-recover        (CI) cycles 2 and 3 made unsolvable (--inject-fault unreachable#2-3):
#                        counted, the plan kept, a later window accepted and streamed
#   bench-latency        (CI) `mcpc bench latency --json` on the weight shift: its JSON
#   walk-dds, kick       long (MCPC_LONG_TESTS=1): the walk over DDS to `mcpc bridge`, the kick
#   walk-preview-dds, kick-preview  long: the walk (over DDS) and the kick in closed loop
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
    status = r["controller_status"]
    if "all-failed" in checks:
        # Every replan fails (--inject-fault all-replans): nothing takes over, the offline plan is
        # played to its end, and run.json and the controller say so.
        assert not accepted, "a window was accepted: " + json.dumps(accepted[:2])
        injected = [x for x in replans if x.get("fault_injected")]
        assert injected, "no cycle had the fault injected"
        for x in replans:
            assert x.get("fault_injected") or x["outcome"] == "no_window", x
        for x in injected:
            assert x["outcome"] in ("failed", "deadline"), x
            assert x["plan_id"] == 1, x
        assert status["failed"] + status["deadline_misses"] == len(injected), status
        assert status["finished_on_offline_plan"] is True, status
        assert status["finished_on"] == "the offline plan", status
        assert status["mode"] in ("degraded", "finished"), status
        # (The sampler's one switch is to the offline plan itself.)
        assert r["final_plan_id"] == 1 and r["plan_switches"] == 1, (r["final_plan_id"],
                                                                     r["plan_switches"])
        assert status["last_failure"] == injected[-1]["status"], status
    else:
        assert accepted, "no replan accepted: " + json.dumps(replans[:5])
    if "windows" in r:
        assert all(x.get("verified") is True for x in accepted), "an accepted window failed verify"
        assert r["windows"]["failing"] == 0 and r["windows"]["verified"] == len(accepted)
    if "own" in checks:
        # --solver own: the warm windows by the own interior-point loop (IPOPT for the first).
        assert r["window_solver"] == "own", r.get("window_solver")
        own = [x for x in accepted if x["solver"] == "own"]
        assert own, "no window accepted from the own solver: " + json.dumps(accepted[:3])
        print("own solver: %d of %d accepted windows, %s ms, %s Newton steps" %
              (len(own), len(accepted), [round(x["solve_ms"]) for x in own],
               [x["iterations"] for x in own]))
    if "recover" in checks:
        # --inject-fault unreachable#2-3: cycles 2 and 3 fail, the executing plan stays, and a
        # later window is accepted and streamed.
        assert len(replans) >= 4, "too few cycles: %d" % len(replans)
        for i, x in enumerate(replans):
            assert bool(x.get("fault_injected")) == (i in (1, 2)), (i, x)
        assert status["inject_fault"] == "unreachable#2-3", status
        before = replans[0]["plan_id"]
        for x in replans[1:3]:
            assert not x["accepted"] and x["outcome"] in ("failed", "deadline"), x
            assert x["plan_id"] == before, ("a faulted cycle changed the plan", x)
            assert x["status"] != "", x
        assert status["failed"] + status["deadline_misses"] >= 2, status
        later = [x for x in replans[3:] if x["accepted"]]
        assert later, "no window accepted after the fault: " + json.dumps(replans[3:])
        print("recovered: window %d accepted at t = %.2f s after the faulted cycles at %.2f and "
              "%.2f s (%s, %s)" % (later[0]["plan_id"], later[0]["t_s"], replans[1]["t_s"],
                                   replans[2]["t_s"], replans[1]["status"], replans[2]["status"]))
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
if "all-failed" in checks:
    # Every reference of the motion and the hold came from the offline plan (id 1), and the robot
    # is at rest at the end: its measured joints still over the hold's last 0.5 s.
    streamed = [x for x in rows if int(float(x["stage"])) >= 2]
    assert streamed and all(int(float(x["plan_id"])) == 1 for x in streamed)
    tail = [x for x in rows if float(x["t_s"]) >= float(rows[-1]["t_s"]) - 0.5]
    joints = [n for n in rows[0].keys() if n.startswith("q_measured_")]
    moved = max(max(float(x[n]) for x in tail) - min(float(x[n]) for x in tail) for n in joints)
    assert moved < 0.01, "not at rest at the end: a joint moved %.4f rad in 0.5 s" % moved
    print("at rest: the joints moved at most %.5f rad over the last 0.5 s" % moved)
if "recover" in checks:
    sent = {int(float(x["plan_id"])) for x in rows}
    accepted_ids = {x["plan_id"] for x in r["replans"][3:] if x["accepted"]}
    assert sent & accepted_ids, "no reference from a window accepted after the fault: %s %s" % (
        sorted(sent), sorted(accepted_ids))
    # From the first faulted cycle to the start of the first window accepted after the fault,
    # every reference came from a plan accepted before the fault.
    before = r["replans"][0]["plan_id"]
    first = next(x for x in r["replans"][3:] if x["accepted"])
    between = [x for x in rows if r["replans"][1]["t_s"] <= float(x["t_s"]) < first["window_start_s"]]
    assert between and all(int(float(x["plan_id"])) <= before for x in between), sorted(
        {int(float(x["plan_id"])) for x in between})
    print("during the fault: %d references, all from plans <= %d" % (len(between), before))
names = rows[0].keys()
for prefix in ("q_", "cmd_", "q_measured_", "fplan_", "fmeas_", "mismatch_") + (
        ("base_x", "base_true_x") if base else ()):
    assert any(n.startswith(prefix) for n in names), "run.csv has no " + prefix + " column"
t = [float(x["t_s"]) for x in rows]
assert t[0] < 0.0 and t[-1] >= r["motion_duration_s"], (t[0], t[-1])
# The commanded joints are the plan's once the blend is over, but within a switch's fade
# (switch_blend_s after each change of plan id, docs/controller.md), where they differ by the
# fading offset, at most the largest the sampler reports (largest_switch_offset_rad).
joint = next(n[2:] for n in names if n.startswith("q_") and not n.startswith("q_measured_"))
inside = [x for x in rows if float(x["t_s"]) >= 0.0]
fade = r.get("switch_blend_s", 0.0)
switches = [float(b["t_s"]) for a, b in zip(inside, inside[1:]) if a["plan_id"] != b["plan_id"]]
fading = lambda t: any(s <= t < s + fade + 1e-9 for s in switches)
exact = [x for x in inside if not fading(float(x["t_s"]))]
assert exact and all(float(x["q_" + joint]) == float(x["cmd_" + joint]) for x in exact)
faded = [abs(float(x["q_" + joint]) - float(x["cmd_" + joint])) for x in inside
         if fading(float(x["t_s"]))]
assert all(d <= r.get("largest_switch_offset_rad", 0.0) + 1e-9 for d in faded), (
    max(faded), r.get("largest_switch_offset_rad"))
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
if "phases" in checks:
    # Per phase of the offline plan: the replans made while it executed (their measured time t in
    # it), how many were accepted, their outcomes and solve times. A phase that begins within
    # δ + 60 ms of the motion's end has nothing left to plan (docs/controller.md) and is not judged.
    durations = [p["duration_s"] for p in json.load(open(directory + "/plan.json"))["phases"]]
    starts = [sum(durations[:k]) for k in range(len(durations))]
    end = sum(durations)
    last_plannable = end - r["controller_status"]["lookahead_s"] - 0.06
    missing = []
    for p, begin in enumerate(starts):
        finish = begin + durations[p]
        mine = [x for x in r["replans"] if begin <= x["t_s"] < finish]
        ok = [x for x in mine if x["accepted"]]
        solve = sorted(x["solve_ms"] for x in mine if x["outcome"] != "no_window")
        print("phase %d (%.2f-%.2f s): %d replans, %d accepted, outcomes %s, solve ms median %s "
              "max %s" % (p, begin, finish, len(mine), len(ok), sorted({x["outcome"] for x in mine}),
                          "%.0f" % solve[len(solve) // 2] if solve else "-",
                          "%.0f" % solve[-1] if solve else "-"))
        if not ok and begin < last_plannable:
            missing.append(p)
    assert not missing, "no replan accepted in phases %s" % missing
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
  weight-shift-preview-own)
    attempt "$work/weight_shift_preview_own" base preview own -- \
      "$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --backend mock --inproc \
      --controller preview --solver own --lookahead 0.8 --replan-deadline 0.7 \
      --windows "$work/weight_shift_preview_own/windows" --no-plots \
      -o "$work/weight_shift_preview_own"
    for window in "$work/weight_shift_preview_own/windows"/*.json; do
      "$mcpc" verify "$window" >/dev/null
    done
    ;;
  fault-killed)
    rm -rf "$work/fault_killed"
    mkdir -p "$work/fault_killed"
    /usr/bin/python3 - "$mcpc" "$config_dir" "$work/fault_killed" <<'PY'
import json, os, re, signal, subprocess, sys, time
mcpc, config_dir, out = sys.argv[1:4]
command = [mcpc, "run", config_dir + "/scenarios/weight_shift.yaml", "--backend", "mock",
           "--controller", "preview", "--lookahead", "0.8", "--replan-deadline", "0.7",
           "--no-plots", "-o", out]
print(" ".join(command), flush=True)
run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
bridge_pid = None
try:
    killed_at = None
    started = time.monotonic()
    # The motion under way: a progress line of the plan stage at t >= 0.4 s.
    for line in run.stdout:
        sys.stdout.write(line)
        m = re.search(r"t +([0-9.]+) s +plan ", line)
        if m and float(m.group(1)) >= 0.4:
            run.send_signal(signal.SIGKILL)
            killed_at = time.monotonic()  # CLOCK_MONOTONIC, as the bridge's log
            break
        assert time.monotonic() - started < 240, "the motion did not start"
    assert killed_at is not None, "mcpc run ended before the motion was under way"
    run.wait()
    assert run.returncode == -signal.SIGKILL, run.returncode
    print("killed mcpc run at %.3f (monotonic)" % killed_at)
    assert not os.path.exists(out + "/run.json"), "a killed run wrote run.json"
    bridge_pid = int(open(out + "/bridge.pid").read())
    os.kill(bridge_pid, 0)  # the bridge outlives its controller
    # The watchdog: hold, then the controlled stop (stop_after_s 0.5 s of config/dds/bridge.yaml).
    deadline = time.monotonic() + 20
    while "controlled stop requested" not in open(out + "/bridge.log").read():
        assert time.monotonic() < deadline, "no controlled stop within 20 s of the kill"
        time.sleep(0.1)
    time.sleep(1.0)  # a reference arriving after the stop would show in the final status
    os.kill(bridge_pid, signal.SIGTERM)
    deadline = time.monotonic() + 15
    while True:
        try:
            os.kill(bridge_pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "the bridge did not stop on SIGTERM"
        time.sleep(0.1)
    bridge_pid = None
finally:
    if run.poll() is None:
        run.kill()
    if bridge_pid is not None:
        os.kill(bridge_pid, signal.SIGTERM)
log = open(out + "/bridge.log").read().splitlines()
event = re.compile(r"^\[mcpc bridge ([0-9.]+)\] (.*)$")
events = [(float(m.group(1)), m.group(2)) for m in map(event.match, log) if m]
after = [(t, e) for t, e in events if t >= killed_at]
for t, e in after:
    print("  bridge %+.3f s after the kill: %s" % (t - killed_at, e))
holds = [(t, e) for t, e in after if e.startswith("watchdog: no reference for") and "holding" in e]
stops = [(t, e) for t, e in after if "controlled stop requested" in e]
assert len(holds) == 1 and len(stops) == 1, "expected one hold and one stop after the kill"
assert holds[0][0] <= stops[0][0], "the stop came before the hold"
assert not [e for t, e in after if e.startswith("resumed") or e.startswith("streaming")], \
    "the bridge streamed again after the kill"
received_at_hold = int(re.search(r"references received ([0-9]+)", holds[0][1]).group(1))
received_at_stop = int(re.search(r"references received ([0-9]+)", stops[0][1]).group(1))
held_seq = int(re.search(r"\(seq ([0-9]+)\)", holds[0][1]).group(1))
status = None
for line in open(out + "/bridge.json"):
    if line.startswith("{"):
        status = json.loads(line)
assert status is not None, "no final status line from the bridge"
print("final status:", json.dumps({k: status[k] for k in (
    "mode", "plan_id", "last_reference_seq", "references_received", "references_applied",
    "watchdog_holds", "watchdog_stops", "resumes", "motion_time_s", "fallen")}))
# Nothing from the controller after the kill: the count of references the bridge received at its
# hold is the count at its stop and at its end, and the last one applied is the one it held.
assert received_at_hold == received_at_stop == status["references_received"], (
    received_at_hold, received_at_stop, status["references_received"])
assert status["last_reference_seq"] == held_seq, (status["last_reference_seq"], held_seq)
assert status["watchdog_stops"] == 1 and status["watchdog_holds"] >= 1, status
assert status["resumes"] == status["watchdog_holds"] - 1, status  # earlier stalls resumed
assert status["plan_id"] >= 1 and status["motion_time_s"] > 0.3, "the motion had not started"
print("killed controller: the bridge held after %.3f s and stopped after %.3f s; %d references, "
      "none after the kill" % (holds[0][0] - killed_at, stops[0][0] - killed_at, received_at_hold))
PY
    ;;
  fault-all-replans)
    attempt "$work/fault_all_replans" base preview all-failed -- \
      "$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --backend mock --inproc \
      --controller preview --lookahead 0.8 --replan-deadline 0.7 --inject-fault all-replans \
      --no-plots -o "$work/fault_all_replans"
    grep -q "finished on the offline plan" "$work/fault_all_replans.log"
    ;;
  fault-recover)
    attempt "$work/fault_recover" base preview recover -- \
      "$mcpc" run "$(dirname "$0")/weight_shift_slow.yaml" --backend mock --inproc \
      --controller preview --lookahead 0.8 --replan-deadline 0.7 \
      --inject-fault 'unreachable#2-3' --windows "$work/fault_recover/windows" --no-plots \
      -o "$work/fault_recover"
    ;;
  bench-latency)
    "$(dirname "$mcpc")/mcpc_bench_latency" --json --scenario weight_shift --lookahead 0.8 \
      --replan-deadline 0.7 --keep "$work/bench_latency" >"$work/bench_latency.json"
    /usr/bin/python3 - "$work/bench_latency.json" <<'PY'
import json, sys
j = json.loads(open(sys.argv[1]).read())
print(json.dumps(j))
for key in ("p50_ms", "p99_ms", "max_ms", "cycles"):
    assert key in j, "no " + key
assert isinstance(j["cycles"], int) and j["cycles"] >= 1, "no window measured: %s" % j
assert 0.0 < j["p50_ms"] <= j["p99_ms"] <= j["max_ms"], j
assert j["cycles"] + j["accepted_not_sent"] == j["accepted"], j
# A window starts at t + δ (0.8 s) after the state it was planned from, which arrived within a
# sampler period of t: the latency cannot be shorter than δ less that period.
assert j["p50_ms"] >= 800.0 - 5.0 - 1.0, j
PY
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
    # The fault hook: a bad form, cycle 0, and without the controller it would break.
    for fault in bogus 'unreachable#0-2' 'unreachable@0.5-0.2'; do
      set +e
      out=$("$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --controller preview \
        --inject-fault "$fault" -o "$work/x" 2>&1)
      status=$?
      set -e
      echo "$out"
      [ "$status" -ne 0 ] && grep -q -- "--inject-fault $fault" <<<"$out"
    done
    set +e
    out=$("$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --inject-fault all-replans \
      -o "$work/x" 2>&1)
    status=$?
    set -e
    echo "$out"
    [ "$status" -ne 0 ] && grep -q "needs --controller preview" <<<"$out"
    set +e
    out=$("$mcpc" run "$config_dir/scenarios/weight_shift.yaml" --solution x.json -o "$work/x" 2>&1)
    status=$?
    set -e
    echo "$out"
    [ "$status" -ne 0 ] && grep -q "goes with --plan" <<<"$out"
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
  walk-preview-dds)
    long_only
    rm -rf "$work/walk_preview"
    "$mcpc" run "$config_dir/scenarios/walk_4_steps.yaml" --backend mock --controller preview \
      --windows "$work/walk_preview/windows" --no-plots -o "$work/walk_preview" |
      tee "$work/walk_preview.log"
    check "$work/walk_preview" dds base preview phases
    for window in "$work/walk_preview/windows"/*.json; do
      if [ -e "$window" ]; then "$mcpc" verify "$window" >/dev/null; fi
    done
    ;;
  kick-preview)
    long_only
    rm -rf "$work/kick_preview"
    "$mcpc" run "$config_dir/scenarios/kick_hand_on_table.yaml" --backend mock --inproc \
      --controller preview --windows "$work/kick_preview/windows" --no-plots \
      -o "$work/kick_preview" | tee "$work/kick_preview.log"
    check "$work/kick_preview" base hand preview phases
    for window in "$work/kick_preview/windows"/*.json; do
      if [ -e "$window" ]; then "$mcpc" verify "$window" >/dev/null; fi
    done
    ;;
  *)
    echo "unknown mode $mode" >&2
    exit 2
    ;;
esac
