#!/usr/bin/env python3
"""Plots DIR/replay.csv (written by `mcpc replay`) into DIR/replay.png: tracking error, base
height and drift, vertical contact forces and foot slip against time."""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_replay.py DIR")
    directory = sys.argv[1]
    with open(os.path.join(directory, "replay.csv")) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_replay.py: replay.csv has no rows")
    report = {}
    try:
        with open(os.path.join(directory, "replay.json")) as f:
            report = json.load(f)
    except OSError:
        pass
    col = lambda name: [float(r[name]) for r in rows]
    t = col("t_s")
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(t, col("tracking_error_rad"), label="max |q - q_ref| over joints")
    ax[0].axhline(0.2, color="r", linestyle="--", label="alarm threshold 0.2 rad")
    ax[0].set_ylabel("tracking error [rad]")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, col("base_z_m"), label="base height")
    ax[1].set_ylabel("base z [m]")
    twin = ax[1].twinx()
    twin.plot(t, [1000 * x for x in col("base_drift_m")], color="tab:orange", label="drift")
    twin.set_ylabel("horizontal drift [mm]", color="tab:orange")
    ax[2].plot(t, col("right_foot_fz_n"), label="right foot")
    ax[2].plot(t, col("left_foot_fz_n"), label="left foot")
    ax[2].set_ylabel("contact force z [N]")
    ax[2].legend(loc="upper right")
    ax[3].plot(t, [1000 * x for x in col("right_foot_slip_m")], label="right foot")
    ax[3].plot(t, [1000 * x for x in col("left_foot_slip_m")], label="left foot")
    ax[3].set_ylabel("foot slip [mm]")
    ax[3].set_xlabel("time from motion start [s]")
    ax[3].legend(loc="upper right")
    title = os.path.basename(report.get("motion", directory))
    if report:
        title += (f" - fell: {report.get('fell')}, max tracking "
                  f"{report.get('max_tracking_error_rad', 0):.4f} rad, drift "
                  f"{1000 * report.get('max_base_drift_m', 0):.1f} mm, slip "
                  f"{1000 * report.get('max_contact_slip_m', 0):.2f} mm")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    out = os.path.join(directory, "replay.png")
    fig.savefig(out, dpi=90)
    print("wrote", out)


if __name__ == "__main__":
    main()
