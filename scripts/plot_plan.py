#!/usr/bin/env python3
"""Plots a planned motion like the paper's figures 5-6: DIR/plan.csv (written by `mcpc plan`,
the `mcpc sample` columns) and DIR/limits.json into DIR/plan_torques.png (every joint torque
that moves, with its limit) and DIR/plan_forces.png (per contact body: the normal force and the
tangential force against the friction bound mu * f_n, summed over its points); with collision
pairs (the `dist_` columns), DIR/plan_distances.png like the paper's figure 7: the signed
distance over time of the closest pairs, with their safety distances."""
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
        sys.exit("usage: plot_plan.py DIR")
    directory = sys.argv[1]
    with open(os.path.join(directory, "plan.csv")) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_plan.py: plan.csv has no rows")
    with open(os.path.join(directory, "limits.json")) as f:
        limits = json.load(f)
    t = [float(r["t_s"]) for r in rows]
    joints = [c[4:] for c in rows[0] if c.startswith("tau_")]
    moving = [j for j in joints if max(abs(float(r["tau_" + j])) for r in rows) > 1e-6]
    cols = 4
    lines = max(1, math.ceil(len(moving) / cols))
    fig, axes = plt.subplots(lines, cols, figsize=(4 * cols, 2.4 * lines), squeeze=False,
                             sharex=True)
    for i, joint in enumerate(moving):
        ax = axes[i // cols][i % cols]
        ax.plot(t, [float(r["tau_" + joint]) for r in rows], lw=1.2)
        effort = limits["joints"].get(joint, {}).get("effort")
        if effort:
            for sign in (1, -1):
                ax.axhline(sign * effort, color="r", ls="--", lw=0.8)
        ax.set_title(joint, fontsize=8)
        ax.tick_params(labelsize=7)
    for i in range(len(moving), lines * cols):
        axes[i // cols][i % cols].axis("off")
    fig.supxlabel("t [s]")
    fig.supylabel("torque [N m] (limits dashed)")
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "plan_torques.png"), dpi=90)
    plt.close(fig)

    contacts = limits["contacts"]
    fig, axes = plt.subplots(len(contacts), 1, figsize=(9, 2.6 * len(contacts)), squeeze=False,
                             sharex=True)
    for ax, (name, info) in zip(axes[:, 0], contacts.items()):
        normal, tangential = [], []
        for r in rows:
            fx = sum(float(r[f"f_{name}_{k}_x"]) for k in range(info["points"]))
            fy = sum(float(r[f"f_{name}_{k}_y"]) for k in range(info["points"]))
            fz = sum(float(r[f"f_{name}_{k}_z"]) for k in range(info["points"]))
            normal.append(fz)
            tangential.append(math.hypot(fx, fy))
        ax.plot(t, normal, label="normal (world z)")
        ax.plot(t, tangential, label="tangential")
        ax.plot(t, [info["friction"] * n for n in normal], "r--", lw=0.8, label="mu * normal")
        ax.set_ylabel(f"{name} [N]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "plan_forces.png"), dpi=90)
    plt.close(fig)

    distances = [c for c in rows[0] if c.startswith("dist_")]
    if distances:
        plot_distances(directory, rows, t, distances, limits.get("collisions", {}))


def plot_distances(directory, rows, t, columns, safety, closest=8):
    """The `closest` pairs by their smallest distance over the motion, one curve each."""
    lowest = {c: min(float(r[c]) for r in rows) for c in columns}
    chosen = sorted(columns, key=lambda c: lowest[c])[:closest]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for c in chosen:
        line, = ax.plot(t, [float(r[c]) for r in rows], lw=1.2, label=c[5:])
        if c in safety:
            ax.axhline(safety[c], color=line.get_color(), ls="--", lw=0.7)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("signed distance [m] (safety dashed)")
    ax.set_title(f"the {len(chosen)} closest of {len(columns)} collision pairs", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "plan_distances.png"), dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
