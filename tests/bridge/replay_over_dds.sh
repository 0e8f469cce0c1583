#!/usr/bin/env bash
# Two processes over DDS: `mcpc bridge --backend mock` (the robot side, MuJoCo physics behind the
# hardware layer's safety wrapper) and `mcpc replay` (the controller side) streaming the
# half-sitting hold; the robot must stay standing and track it, measured from what the bridge
# publishes (joint states, and the mock's ground truth on rt/mcpc/base_state).
set -euo pipefail
mcpc="$1"
config_dir="$2"
out="$(mktemp -d)"
export CYCLONEDDS_URI="file://$config_dir/dds/loopback.xml"
domain=$((100 + RANDOM % 100))
"$mcpc" bridge --backend mock --domain "$domain" --topic-suffix _replaytest --duration 60 \
  > "$out/bridge.log" 2>&1 &
bridge=$!
trap 'kill "$bridge" 2>/dev/null || true; wait "$bridge" 2>/dev/null || true' EXIT
"$mcpc" replay "$config_dir/motions/half_sitting_hold.csv" --backend mock --domain "$domain" \
  --topic-suffix _replaytest --no-plots -o "$out/replay" > "$out/replay.log" 2>&1 || {
  echo "replay failed:"; cat "$out/replay.log"; echo "bridge:"; cat "$out/bridge.log"; exit 1; }
/usr/bin/python3 - "$out/replay/replay.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps(r, indent=1))
assert r["mode"] == "dds", r["mode"]
assert r["fell"] is False, "the robot fell"
assert r["max_tracking_error_rad"] < 0.05, r["max_tracking_error_rad"]
assert r["max_base_drift_m"] < 0.02, r["max_base_drift_m"]
# The two 5 ms loops are not synchronised: a cycle may see no new state; most must.
assert r["cycles"] > 0 and r["cycles_without_fresh_state"] < 0.5 * r["cycles"]
PY
echo "replay over DDS: robot standing, tracking within 0.05 rad"
