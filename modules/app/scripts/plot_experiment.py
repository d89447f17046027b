#!/usr/bin/python3
"""Plots of one seed of amm-experiment, like the thesis's figures 4.3-4.15.

Usage: plot_experiment.py SPEC.json
SPEC: {"steps": {"static": csv, "adaptive": csv, "oracle": csv}, "true_params": csv,
       "dead_reckoning": csv (optional, error plot only), "change_step": int|null, "title": str,
       "out": {"error.png": path, "params_V.png": path, "params_W.png": path, "weights.png": path},
       "channels": ["V", "W"], "coefficients": ["v", "w", "1"]}   (optional; the laser world:
       X, Y, P and t, r, 1, with params_X.png, params_Y.png, params_P.png)
Run with Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy).
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLORS = {"static": "tab:red", "adaptive": "tab:blue", "oracle": "tab:green", "dead reckoning": "tab:gray"}


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {k: [] for k in rows[0].keys()} if rows else {}
    for r in rows:
        for k, v in r.items():
            cols[k].append(float(v) if v not in ("", None) else float("nan"))
    return cols


def mark_change(ax, change):
    if change:
        ax.axvline(change, color="gray", linestyle=":", linewidth=1)


def save(fig, path):
    fig.tight_layout()
    # the output path is a staged temporary name: give the format explicitly
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def main():
    spec = json.load(open(sys.argv[1]))
    runs = {m: read(p) for m, p in spec["steps"].items()}
    truth = read(spec["true_params"])
    change = spec.get("change_step")
    title = spec.get("title", "")

    fig, ax = plt.subplots(figsize=(8, 4))
    for m, r in runs.items():
        ax.plot(r["step"], r["err_xy"], label=m, color=COLORS.get(m), linewidth=1)
    if spec.get("dead_reckoning"):
        dr = read(spec["dead_reckoning"])
        ax.plot(dr["step"], dr["err_xy"], label="dead reckoning", color=COLORS["dead reckoning"], linewidth=1,
                linestyle="--")
    mark_change(ax, change)
    ax.set_xlabel("step")
    ax.set_ylabel("position error [m]")
    ax.set_title("Localisation error - " + title)
    ax.legend()
    save(fig, spec["out"]["error.png"])

    # The motion model's channels and coefficient suffixes (velocity: V, W and
    # v, w, 1; the laser world's odometry model: X, Y, P and t, r, 1).
    for ch in spec.get("channels", ["V", "W"]):
        fig, ax = plt.subplots(figsize=(8, 4))
        for k, style in zip(spec.get("coefficients", ["v", "w", "1"]), ("-", "--", ":")):
            name = "a_%s%s" % (ch, k)
            if name in runs["adaptive"]:
                ax.plot(runs["adaptive"]["step"], runs["adaptive"][name], style, color="tab:blue",
                        label=name + " learned")
            if name in truth:
                ax.plot(truth["step"], truth[name], style, color="black", linewidth=0.8, label=name + " true")
        mark_change(ax, change)
        ax.set_yscale("log")
        ax.set_xlabel("step")
        ax.set_ylabel("variance coefficient")
        ax.set_title("Motion noise of %s - %s" % (ch, title))
        ax.legend(fontsize=8, ncol=2)
        save(fig, spec["out"]["params_%s.png" % ch])

    fig, ax = plt.subplots(figsize=(8, 4))
    for m, r in runs.items():
        if "max_minus_mean_w" in r:
            ax.plot(r["step"], r["max_minus_mean_w"], label=m, color=COLORS.get(m), linewidth=1)
        else:
            ax.plot(r["step"], r["ess"], label=m + " (ESS)", color=COLORS.get(m), linewidth=1)
    mark_change(ax, change)
    ax.set_xlabel("step")
    ax.set_ylabel("max - mean particle weight")
    ax.set_yscale("log")
    ax.set_title("Particle weights - " + title)
    ax.legend()
    save(fig, spec["out"]["weights.png"])


if __name__ == "__main__":
    main()
