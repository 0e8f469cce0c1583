#!/usr/bin/env python3
"""Tests of `mcpc view` and `mcpc report` (tests/viewer, registered with ctest).

  test_viewer.py MCPC REPO OUT cli      bad input: clear messages, non-zero exit, an error report;
                                        the reports of real plans (stand_both_feet, a reduced kick
                                        with its table), of a run, and of the replay of a sampled
                                        plan, read back from their data
  test_viewer.py MCPC REPO OUT browser  headless Chromium: `mcpc view` of a shipped motion and the
                                        report.html of a real plan opened from disk; the robot
                                        and charts drawn without console errors, the joint angles
                                        the page reports at two times equal to `mcpc sample`'s, a
                                        screenshot that is not blank (saved in OUT); the kick's
                                        report draws its table
The browser test exits 77 (ctest: skipped) when Chromium or chromedriver is not installed.
"""
import bisect
import json
import math
import os
import re
import shutil
import socket
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import browser  # noqa: E402

SKIP = 77


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)
    print("ok: " + message)


def read_csv(path):
    names, rows = None, []
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            cells = [c.strip() for c in line.split(",")]
            if names is None:
                names = cells
            else:
                rows.append([float(c) for c in cells])
    return {name: [row[i] for row in rows] for i, name in enumerate(names)}


def interpolate(t, x, time_s):
    """Linear interpolation holding the ends, as the page and `mcpc replay` do."""
    if time_s <= t[0]:
        return x[0]
    if time_s >= t[-1]:
        return x[-1]
    i = bisect.bisect_right(t, time_s)
    s = (time_s - t[i - 1]) / (t[i] - t[i - 1])
    return x[i - 1] + s * (x[i] - x[i - 1])


def robot_joints(repo):
    """joint_order and half_sitting of the shipped robot YAML (a few lines of it, no YAML module)."""
    joints, half_sitting, section = [], {}, None
    with open(os.path.join(repo, "config/robots/hrp2/hrp2.yaml")) as f:
        for line in f:
            if not line.startswith(" "):
                section = line.split(":")[0].strip()
                continue
            if section == "joint_order" and line.strip().startswith("- "):
                joints.append(line.strip()[2:].strip())
            elif section == "half_sitting" and ":" in line:
                name, value = line.split(":")
                half_sitting[name.strip()] = float(value.split("#")[0])
    return joints, half_sitting


def plan_scenario(mcpc, repo, name, directory, *options):
    """A real plan of a shipped scenario, made by `mcpc plan` from the repository root with the
    scenario's relative path, as a user types it. Returns plan.json's path."""
    result = subprocess.run([mcpc, "plan", f"config/scenarios/{name}.yaml", "-o", directory,
                             "--quiet", *options], cwd=repo, capture_output=True, text=True,
                            timeout=600)
    plan = os.path.join(directory, "plan.json")
    if not os.path.exists(plan):
        fail(f"mcpc plan {name} wrote no plan.json: {result.stdout[-500:]} {result.stderr[-500:]}")
    return plan


def sample_plan(mcpc, plan, rate_hz, path):
    """`mcpc sample PLAN --rate HZ` into `path`; its columns."""
    result = run_mcpc(mcpc, "sample", plan, "--rate", str(rate_hz))
    if result.returncode != 0:
        fail(f"mcpc sample {plan}: {result.stderr.strip()[:300]}")
    with open(path, "w") as f:
        f.write(result.stdout)
    return read_csv(path)


def joints_at(samples):
    """t -> {joint: rad} of a sampled CSV, interpolated as the page does."""
    def at(t):
        return {name[2:]: interpolate(samples["t_s"], x, t) for name, x in samples.items()
                if name.startswith("q_") and not name.startswith("q_measured_")}
    return at


def run_mcpc(mcpc, *args):
    return subprocess.run([mcpc, *args], capture_output=True, text=True, timeout=120)


def cli_tests(mcpc, repo, out):
    result = run_mcpc(mcpc, "view", os.path.join(out, "no-such-file.csv"))
    check(result.returncode != 0 and "no such file" in result.stderr,
          f"a missing file is refused by name: {result.stderr.strip()}")

    bad_joint = os.path.join(out, "bad_joint.csv")
    with open(bad_joint, "w") as f:
        f.write("t_s,q_RARM_JOINT0,q_NOT_A_JOINT\n0,0,0\n1,0.1,0.2\n")
    result = run_mcpc(mcpc, "view", bad_joint, "--port", "0")
    check(result.returncode != 0 and "q_NOT_A_JOINT" in result.stderr
          and "has no joint NOT_A_JOINT" in result.stderr,
          f"a joint column the robot lacks is named: {result.stderr.strip()[:160]}")

    not_a_number = os.path.join(out, "not_a_number.csv")
    with open(not_a_number, "w") as f:
        f.write("t_s,q_RARM_JOINT0\n0,0\n1,abc\n")
    result = run_mcpc(mcpc, "view", not_a_number)
    check(result.returncode != 0 and "not_a_number.csv:3: q_RARM_JOINT0 is not a number" in result.stderr,
          f"a cell that is not a number is named by line: {result.stderr.strip()[-80:]}")

    broken_urdf = os.path.join(out, "broken.urdf")
    with open(broken_urdf, "w") as f:
        f.write("<robot name='broken'><link name='a'></robot>\n")
    result = run_mcpc(mcpc, "view", os.path.join(repo, "config/motions/arm_wave.csv"),
                      "--robot", broken_urdf)
    check(result.returncode != 0 and "does not load" in result.stderr and "broken.urdf" in result.stderr,
          f"a URDF that does not load is named: {result.stderr.strip()[:160]}")

    not_output = os.path.join(out, "empty_dir")
    os.makedirs(not_output, exist_ok=True)
    result = run_mcpc(mcpc, "report", not_output)
    report = os.path.join(not_output, "report.html")
    check(result.returncode == 1 and "plan.json, replay.csv or run.csv" in result.stderr,
          f"report of a directory that is no output: {result.stderr.strip()[:160]}")
    with open(report) as f:
        text = f.read()
    check("plan.json, replay.csv or run.csv" in text, "the error report carries the message")

    plan_dir = os.path.join(out, "plan")
    plan = plan_scenario(mcpc, repo, "stand_both_feet", plan_dir)
    samples = sample_plan(mcpc, plan, 100, os.path.join(out, "stand_100hz.csv"))
    result = run_mcpc(mcpc, "report", plan_dir)
    check(result.returncode == 0 and os.path.exists(os.path.join(plan_dir, "report.html")),
          f"report of a real plan (stand_both_feet): {result.stdout.strip()}")
    with open(os.path.join(plan_dir, "report.html")) as f:
        text = f.read()
    check(not re.search(r"<script[^>]+src=", text) and "<link rel=\"stylesheet\" href" not in text,
          "report.html loads no script or style from elsewhere")
    data = report_data(os.path.join(plan_dir, "report.html"))
    check(data["kind"] == "plan" and [o["name"] for o in data["obstacles"]] == ["floor"]
          and data["summary"]["scenario"] == "stand_both_feet",
          "a plan's report: its scenario's obstacles (the floor) and name")
    expected = joints_at(samples)
    worst = max(abs(data["q"][j][i] - q) for i, t in enumerate(data["t"])
                for j, q in expected(t).items())
    check(len(data["t"]) == len(samples["t_s"]) and worst < 2e-6,
          f"the plan's joint angles are mcpc sample's at 100 Hz, sampled in-process "
          f"({len(data['t'])} samples, worst difference {worst:.1e} rad)")
    weight = sum(p["f"][2][0] for c in data["contacts"] for p in c["points"])
    check(data["contacts"] and all(c["forces_source"] == "file" for c in data["contacts"])
          and abs(weight - 58.5 * 9.81) < 0.05 * 58.5 * 9.81,
          f"a plan's contact forces are the sampler's: the feet carry {weight:.1f} N at rest")

    not_plan = os.path.join(out, "not_a_plan")
    os.makedirs(not_plan, exist_ok=True)
    with open(os.path.join(not_plan, "plan.json"), "w") as f:
        json.dump({"robot": "config/robots/hrp2/hrp2.yaml"}, f)
    result = run_mcpc(mcpc, "view", os.path.join(not_plan, "plan.json"))
    check(result.returncode != 0 and "not_a_plan/plan.json: format" in result.stderr,
          f"a plan.json mcpc did not write is refused as planner::read_plan refuses it: "
          f"{result.stderr.strip()[:200]}")

    kick_tests(mcpc, repo, out)
    replay_tests(mcpc, repo, out, plan)
    data_tests(mcpc, repo, out)
    server_tests(mcpc, repo)


def report_data(path):
    """window.MCPC_DATA of a report.html."""
    with open(path) as f:
        text = f.read()
    start = text.index("window.MCPC_DATA = ") + len("window.MCPC_DATA = ")
    return json.loads(text[start:text.index(";</script>", start)])


def server_tests(mcpc, repo):
    """The server of `mcpc view`: the page, its data and files, 404 otherwise, loopback only."""
    import urllib.error
    import urllib.request
    server = ViewServer(mcpc, os.path.join(repo, "config/motions/slow_squat.csv"))
    try:
        def get(path, method="GET"):
            request = urllib.request.Request(server.url + path, method=method)
            try:
                with urllib.request.urlopen(request, timeout=20) as response:
                    return response.status, response.headers.get("Content-Type"), response.read()
            except urllib.error.HTTPError as error:
                return error.code, None, b""
        status, kind, body = get("")
        check(status == 200 and kind.startswith("text/html") and b"window.MCPC_DATA" in body,
              "GET / is the page with its data")
        status, _, body = get("data.json")
        check(status == 200 and json.loads(body)["kind"] == "motion", "GET /data.json")
        status, kind, body = get("static/vendor/three-urdf.min.js")
        check(status == 200 and kind.startswith("text/javascript") and len(body) > 100000,
              "GET /static/vendor/three-urdf.min.js")
        status, _, body = get("static/viewer.js", "HEAD")
        check(status == 200 and body == b"", "HEAD /static/viewer.js")
        check(get("static/../CMakeLists.txt")[0] == 404 and get("nothing")[0] == 404,
              "anything else is 404")
        port = int(server.url.rstrip("/").rsplit(":", 1)[1])
        others = {a[4][0] for a in socket.getaddrinfo(socket.gethostname(), port, socket.AF_INET)}
        others = [a for a in others if not a.startswith("127.")]
        for address in others:
            with socket.socket() as s:
                s.settimeout(5)
                check(s.connect_ex((address, port)) != 0,
                      f"the server does not answer on {address}, only on 127.0.0.1")
    finally:
        server.close()
    check(server.process.returncode == 0, "mcpc view stops on SIGTERM with status 0")


def data_tests(mcpc, repo, out):
    """What the C++ side puts in the page's data, read back from report.html."""
    report = os.path.join(out, "arm_wave.html")
    result = run_mcpc(mcpc, "report", os.path.join(repo, "config/motions/arm_wave.csv"), "-o", report)
    check(result.returncode == 0, "report of a motion CSV")
    data = report_data(report)
    feet = [c for c in data["contacts"] if "foot" in c["name"]]
    lowest = min(min(z) for c in feet for p in c["points"] for z in [p["p"][2]])
    check(len(feet) == 2 and abs(lowest) < 1e-6 and all(min(c["active"]) == 1 for c in feet),
          f"a motion stands on its two feet: the base is placed with the lowest sole point at z = 0 "
          f"({lowest:.1e} m)")
    com = data["com"]
    check(len(com[2]) == len(data["t"]) and 0.6 < com[2][0] < 0.9,
          f"the centre of mass per sample from the model layer (z = {com[2][0]:.3f} m at t = 0)")
    weight = sum(p["f"][2][0] for c in data["contacts"] for p in c["points"])
    knees = data["tau"]["RLEG_JOINT3"][0], data["tau"]["LLEG_JOINT3"][0]
    check(data["tau_source"] == "inverse dynamics" and abs(weight - 58.5 * 9.81) < 0.01 * 58.5 * 9.81
          and knees[0] < -10 and abs(knees[0] - knees[1]) < 0.02 * abs(knees[0]),
          f"a motion's torques and contact forces by inverse dynamics: the feet carry {weight:.1f} N "
          f"at rest, the knees {knees[0]:.1f} and {knees[1]:.1f} N·m")
    _, half_sitting = robot_joints(repo)
    check(abs(data["q"]["LLEG_JOINT3"][-1] - half_sitting["LLEG_JOINT3"]) < 1e-6,
          "a joint the motion does not list is at half-sitting")

    run_dir = os.path.join(out, "run")
    os.makedirs(run_dir, exist_ok=True)
    plan = plan_scenario(mcpc, repo, "stand_both_feet", os.path.join(out, "run_plan"))
    shutil.copy(plan, os.path.join(run_dir, "plan.json"))
    sample_plan(mcpc, plan, 100, os.path.join(run_dir, "run.csv"))
    with open(os.path.join(run_dir, "run.csv")) as f:
        lines = f.read().splitlines()
    header = lines[0].split(",")
    column = header.index("q_RARM_JOINT0")
    lines = [lines[0] + ",q_measured_RARM_JOINT0,dist_RARM_LINK5_floor"] + [
        line + "," + str(float(line.split(",")[column]) + 0.01) + ",0.3" for line in lines[1:]]
    with open(os.path.join(run_dir, "run.csv"), "w") as f:
        f.write("\n".join(lines) + "\n")
    result = run_mcpc(mcpc, "report", run_dir)
    check(result.returncode == 0, f"report of a run directory: {result.stderr.strip()[:200]}")
    data = report_data(os.path.join(run_dir, "report.html"))
    measured, planned = data["q_measured"]["RARM_JOINT0"], data["q"]["RARM_JOINT0"]
    check(list(data["q_measured"]) == ["RARM_JOINT0"]
          and max(abs(m - p - 0.01) for m, p in zip(measured, planned)) < 2e-6,
          "a run's measured angles (q_measured_<joint>) beside the planned ones")
    right = next(c for c in data["contacts"] if c["name"] == "right_foot")
    check(len(right["points"]) == 4 and min(right["active"]) == 1,
          "the sampled columns' contacts: four points per sole, in contact throughout")
    check([s["group"] for s in data["series"]] == ["Collision distances"], "collision distances")
    check(data["kind"] == "run" and [o["name"] for o in data["obstacles"]] == ["floor"],
          "a run directory shows run.csv with the obstacles of the plan.json beside it")


def kick_tests(mcpc, repo, out):
    """The kick's report carries its table. A reduced kick (IPOPT stopped after a few iterations
    per margin round: a real plan.json of the kick's scenario, not a solved one) keeps the test
    fast; the long tests plan it fully."""
    kick_dir = os.path.join(out, "kick")
    plan = plan_scenario(mcpc, repo, "kick_hand_on_table", kick_dir, "--max-iterations", "3")
    data = report_data(os.path.join(kick_dir, "report.html"))
    names = [o["name"] for o in data["obstacles"]]
    check(data["kind"] == "plan" and names == ["floor", "table"],
          f"the kick's report.html (written by mcpc plan) carries its obstacles: {names}")
    table = data["obstacles"][1]
    check(table["type"] == "box" and table["size"] == [0.52, 0.56, 0.70]
          and table["position"] == [0.34, -0.52, 0.35] and table["quaternion"] == [1.0, 0.0, 0.0, 0.0],
          "the table's size and pose are the scenario's")
    hand = next(c for c in data["contacts"] if c["name"] == "right_hand")
    check(max(hand["active"]) == 1 and min(hand["active"]) == 0,
          "the hand is in contact in some phases only")
    return plan


def replay_tests(mcpc, repo, out, plan):
    """The demo's path: a plan sampled by `mcpc sample`, replayed on the mock robot in-process;
    its report.html is written and shows the motion."""
    sampled = os.path.join(out, "stand_sampled.csv")
    samples = sample_plan(mcpc, plan, 200, sampled)
    replay_dir = os.path.join(out, "stand_replay")
    result = subprocess.run([mcpc, "replay", sampled, "--backend", "mock", "--inproc", "-o",
                             replay_dir, "--no-plots"], capture_output=True, text=True, timeout=300)
    output = result.stdout + result.stderr
    check(result.returncode == 0 and "not written" not in output
          and os.path.exists(os.path.join(replay_dir, "report.html")),
          f"the replay of a sampled plan writes its report.html: {output.strip()[-200:]}")
    data = report_data(os.path.join(replay_dir, "report.html"))
    blend = data["summary"]["blend_s"]
    expected = joints_at(samples)
    i = next(k for k, t in enumerate(data["t"]) if t > blend + 0.5)
    want = expected(data["t"][i] - blend)
    worst = max(abs(data["q"][j][i] - q) for j, q in want.items())
    check(data["kind"] == "replay" and data["error"] is None and worst < 1e-5,
          f"the replay's page shows the sampled plan's joint angles after the blend "
          f"(worst difference {worst:.1e} rad)")


class ViewServer:
    def __init__(self, mcpc, path):
        self.process = subprocess.Popen([mcpc, "view", path, "--port", "0"], stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        match = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
        if not match:
            self.close()
            fail(f"mcpc view printed no address: {line!r} {self.process.stderr.read()[:500]}")
        self.url = match.group(1)
        print(f"ok: mcpc view serves at {self.url}")

    def close(self):
        self.process.terminate()
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
        self.process.stdout.close()
        self.process.stderr.close()


def check_page(b, url, name, expected, times, out, min_charts, kinematics=False):
    """Opens url; checks it drew the robot and the charts without console errors, the joint
    angles at `times` against `expected(t) -> {joint: rad}` and that a screenshot is not blank."""
    started = time.time()
    b.open(url)
    b.wait_for("return window.mcpcViewer && window.mcpcViewer.ready", timeout_s=60)
    state = b.run("const v = window.mcpcViewer; return {error: v.error, errors: v.errors,"
                  " charts: v.charts, meshes: v.robotMeshes, timings_ms: v.timings_ms};")
    print(f"   {name}: ready after {time.time() - started:.1f} s: {state}")
    check(state["error"] is None and not state["errors"], f"{name}: no error on the page")
    check(state["meshes"] >= 10, f"{name}: the robot is drawn ({state['meshes']} meshes)")
    check(state["charts"] >= min_charts, f"{name}: {state['charts']} charts drawn")
    for t in times:
        reached = b.run("return window.mcpcViewer.setTime(arguments[0]);", t)
        values = b.run("return window.mcpcViewer.jointValues();")
        want = expected(t)
        worst = max(abs(values[j] - q) for j, q in want.items())
        check(abs(reached - t) < 1e-9 and worst < 2e-6,
              f"{name}: at t = {t} s the page's {len(want)} joint angles equal the file's "
              f"(worst difference {worst:.2e} rad)")
    if kinematics:
        # Play at 2x for a moment from t = 1 s: time moves on, the robot with it.
        b.run("window.mcpcViewer.setTime(1.0); window.mcpcViewer.setSpeed(2);"
              " window.mcpcViewer.play();")
        time.sleep(1.0)
        played = b.run("window.mcpcViewer.pause(); return window.mcpcViewer.time();")
        check(played > 1.05, f"{name}: play moves the time on (1 s -> {played:.2f} s)")
        # The contact points the model layer placed (C++) against the drawn robot's links
        # (urdf-loader in the browser), at a sample time.
        worst, count = b.run("""
            const data = window.MCPC_DATA, v = window.mcpcViewer;
            const i = Math.floor(data.t.length / 2);
            v.setTime(data.t[i]);
            let worst = 0, count = 0;
            for (const contact of data.contacts) for (const point of contact.points) {
              const link = v.linkPosition(point.name);
              if (!link) continue;
              for (let k = 0; k < 3; ++k) worst = Math.max(worst, Math.abs(link[k] - point.p[k][i]));
              count += 1;
            }
            return [worst, count];""")
        check(count >= 8 and worst < 1e-5,
              f"{name}: {count} contact points from the model layer sit on the drawn robot's "
              f"links (worst {worst:.1e} m)")
    b.run("window.mcpcViewer.setTime(arguments[0]);", times[-1])
    time.sleep(0.3)  # the charts' cursor update
    shot = os.path.join(out, f"{name}.png")
    png = b.screenshot()
    with open(shot, "wb") as f:
        f.write(png)
    colours, busy = browser.image_stats(b.screenshot("#scene"))
    check(colours > 50 and busy > 0.02,
          f"{name}: the screenshot ({shot}) is not blank: the 3D view has {colours} colours, "
          f"{100 * busy:.0f} % of it unlike its background")
    severe = [e for e in b.console() if e.get("level") == "SEVERE"]
    check(not severe, f"{name}: no console errors {severe[:3]}")


def browser_tests(mcpc, repo, out):
    found = browser.find_chromium()
    if not found:
        print("SKIP: Chromium or chromedriver is not installed (scripts/setup-deps installs "
              "chromium and chromium-driver)")
        sys.exit(SKIP)
    motion_path = os.path.join(repo, "config/motions/arm_wave.csv")
    motion = read_csv(motion_path)

    def motion_at(t):
        return {name[2:]: interpolate(motion["t_s"], x, t) for name, x in motion.items()
                if name.startswith("q_")}

    plan_dir = os.path.join(out, "browser_plan")
    plan = plan_scenario(mcpc, repo, "stand_both_feet", plan_dir)
    plan_at = joints_at(sample_plan(mcpc, plan, 100, os.path.join(out, "browser_plan.csv")))
    kick_dir = os.path.join(out, "browser_kick")
    plan_scenario(mcpc, repo, "kick_hand_on_table", kick_dir, "--max-iterations", "3")

    result = run_mcpc(mcpc, "report", plan_dir)
    check(result.returncode == 0, f"mcpc report {plan_dir}: {result.stdout.strip()}")
    error_dir = os.path.join(out, "browser_error")
    os.makedirs(error_dir, exist_ok=True)
    with open(os.path.join(error_dir, "run.csv"), "w") as f:
        f.write("t_s,q_NOT_A_JOINT\n0,0\n")
    run_mcpc(mcpc, "report", error_dir)

    server = ViewServer(mcpc, motion_path)
    b = browser.Browser(*found)
    try:
        check_page(b, server.url, "view_arm_wave", motion_at, [2.537, 6.25], out, min_charts=5,
                   kinematics=True)
        check_page(b, "file://" + os.path.join(plan_dir, "report.html"), "report_plan", plan_at,
                   [0.25, 0.4321], out, min_charts=4)
        kick_report = "file://" + os.path.join(kick_dir, "report.html")
        b.open(kick_report)
        b.wait_for("return window.mcpcViewer && window.mcpcViewer.ready", timeout_s=60)
        drawn = b.run("return [window.mcpcViewer.error, window.mcpcViewer.obstacles,"
                      " document.getElementById('show-obstacles').checked];")
        check(drawn[0] is None and drawn[1] == ["floor", "table"] and drawn[2],
              f"the kick's report draws its floor and table, the obstacles box ticked: {drawn}")
        b.run("window.mcpcViewer.setTime(1.0);")
        time.sleep(0.3)
        shot = os.path.join(out, "report_kick.png")
        with open(shot, "wb") as f:
            f.write(b.screenshot())
        print(f"ok: the kick's report, screenshot {shot}")
        b.open("file://" + os.path.join(error_dir, "report.html"))
        b.wait_for("return window.mcpcViewer && window.mcpcViewer.ready")
        shown = b.run("return [window.mcpcViewer.error, document.getElementById('banner').textContent];")
        check(shown[0] and "NOT_A_JOINT" in shown[1], f"an error report shows the error: {shown[1][:120]}")
    finally:
        b.close()
        server.close()


def main():
    mcpc, repo, out, which = sys.argv[1:5]
    os.makedirs(out, exist_ok=True)
    {"cli": cli_tests, "browser": browser_tests}[which](mcpc, repo, out)
    print("PASS")


if __name__ == "__main__":
    main()
