#!/usr/bin/env bash
# `mcpc bench dds` runs every series end to end (a real bridge, the echo, ddsperf ping/pong, the
# bare thread hand-offs) and prints the JSON its users parse. Timings are not judged; only that
# each series measured.
set -euo pipefail
bench="$1"
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
"$bench" --json --seconds 2 --rounds 1 --rates 200 --series bridge,ddsperf,echo,handoffs > "$out"
/usr/bin/python3 - "$out" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["rounds"] == 1 and r["cpu"] == "all", r
for series in ("bridge", "ddsperf", "echo", "handoffs"):
    entries = r[series]
    assert len(entries) == 1, (series, entries)
    e = entries[0]
    assert e["rate_hz"] == 200.0, e
    assert e["sent"] > 0 and e["lost"] < e["sent"], (series, e)
    assert 0 < e["p50_us"] <= e["p99_us"] <= e["max_us"], (series, e)
    # Every round trip is timed for the bridge, the echo and the hand-offs, not for ddsperf.
    if series == "ddsperf":
        assert "p99_us_all" not in e, e
    else:
        assert 0 < e["p50_us_all"] <= e["p99_us_all"] <= e["max_us"], (series, e)
assert r["ddsperf_sized"] == [], "not asked for"
print("bench dds: every series measured")
PY
# A bad option value is refused with a message naming it, before anything runs.
if "$bench" --bridge-priority high > /dev/null 2> "$out"; then
  echo "bench dds accepted --bridge-priority high" >&2
  exit 1
fi
# CLI11 names the option and what it takes.
grep -q -- "--bridge-priority: Value high not in range 0 to 99 (expected INT" "$out"
