#!/usr/bin/env python3
"""Plots DIR/run.csv (written by `mcpc run`) into DIR/run.png: tracking error, base position
estimated against true, planned against measured vertical contact forces with the periods where
the sensed contact disagrees with the plan, and contact slip, against motion time."""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_run.py DIR")
    directory = sys.argv[1]
    with open(os.path.join(directory, "run.csv")) as f:
        reader = csv.DictReader(f)
        names = reader.fieldnames or []
        rows = list(reader)
    if not rows:
        sys.exit("plot_run.py: run.csv has no rows")
    report = {}
    try:
        with open(os.path.join(directory, "run.json")) as f:
            report = json.load(f)
    except OSError:
        pass
    col = lambda name: [float(r[name]) for r in rows]
    t = col("t_s")
    contacts = [n[len("active_"):] for n in names if n.startswith("active_")]
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, col("tracking_rad"), label="max |q_measured - q_cmd| over joints")
    ax[0].axhline(0.2, color="r", linestyle="--", label="alarm threshold 0.2 rad")
    ax[0].axvline(0.0, color="k", linewidth=0.5)
    ax[0].set_ylabel("tracking error [rad]")
    ax[0].legend(loc="upper right", fontsize=8)
    for axis, color in zip("xyz", ("tab:blue", "tab:green", "tab:purple")):
        ax[1].plot(t, col("base_plan_" + axis), color=color, linestyle=":", label="planned " + axis)
        ax[1].plot(t, col("base_" + axis), color=color, label="estimated " + axis)
        true = col("base_true_" + axis)
        if not all(math.isnan(v) for v in true):
            ax[1].plot(t, true, color=color, linestyle="--", label="true " + axis)
    ax[1].set_ylabel("base position [m]")
    ax[1].legend(loc="upper right", fontsize=7, ncol=3)
    for c in contacts:
        line, = ax[2].plot(t, col("fplan_" + c + "_z"), linestyle="--", label=c + " planned")
        ax[2].plot(t, col("fmeas_" + c + "_z"), color=line.get_color(), label=c + " measured")
        mismatch = col("mismatch_" + c)
        spans = [ti for ti, m in zip(t, mismatch) if m > 0.5]
        if spans:
            ax[2].plot(spans, [0.0] * len(spans), "x", color=line.get_color(),
                       label=c + " mismatch")
    ax[2].set_ylabel("contact force z [N]")
    ax[2].legend(loc="upper right", fontsize=7, ncol=2)
    for c in contacts:
        ax[3].plot(t, [1000 * v for v in col("slip_" + c)], label=c)
    ax[3].set_ylabel("contact slip [mm]")
    ax[3].set_xlabel("motion time [s] (the blend before 0)")
    ax[3].legend(loc="upper right", fontsize=8)
    title = report.get("scenario", os.path.basename(directory))
    if report:
        estimate = report.get("max_base_estimate_error_m")
        title += (f" ({report.get('backend')}, {report.get('mode')}) - completed: "
                  f"{report.get('completed')}, fell: {report.get('fell')}, stream gaps "
                  f"{report.get('stream_gaps')}, max tracking "
                  f"{report.get('max_tracking_error_rad', 0):.4f} rad, slip "
                  f"{1000 * report.get('max_contact_slip_m', 0):.2f} mm, base estimate "
                  + ("n/a" if estimate is None else f"{1000 * estimate:.1f} mm"))
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    out = os.path.join(directory, "run.png")
    fig.savefig(out, dpi=90)
    print("wrote", out)


if __name__ == "__main__":
    main()
