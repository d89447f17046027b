#!/usr/bin/python3
"""Plot of amm-sonar-motion: landmarks per block, matches per pair and the
fitted along-track shift against the navigation offset.

usage: plot_sonar_motion.py MOTION_CSV BLOCKS_CSV OUT_PNG
Run with /usr/bin/python3 (matplotlib); OUT_PNG may have any extension, the
format is always PNG.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    motion, blocks, out = sys.argv[1], sys.argv[2], sys.argv[3]
    m, b = rows(motion), rows(blocks)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    ax[0].bar([int(r["block"]) for r in b], [int(r["landmarks"]) for r in b], label="landmarks (capped)")
    ax[0].plot([int(r["block"]) for r in b], [int(r["keypoints_detected"]) for r in b], "k.", label="SIFT keypoints")
    ax[0].set_yscale("symlog")
    ax[0].set_xlabel("block")
    ax[0].set_ylabel("count")
    ax[0].set_title("keypoints per block")
    ax[0].legend()
    lab = [f'{r["block_a"]}-{r["block_b"]}' for r in m]
    shared = [int(r["shared_pings"]) > 0 for r in m]
    ax[1].bar(range(len(m)), [int(r["matches"]) for r in m], color=["C0" if s else "C3" for s in shared])
    ax[1].bar(range(len(m)), [int(r["inliers"]) for r in m], color="none", edgecolor="k", hatch="//")
    ax[1].set_xticks(range(len(m)))
    ax[1].set_xticklabels(lab, rotation=90, fontsize=7)
    ax[1].set_ylabel("matches (hatched: RANSAC inliers)")
    ax[1].set_title("blue: blocks share pings, red: disjoint")
    ok = [r for r in m if r["ok"] == "1"]
    if ok:
        nav = [float(r["nav_offset_m"]) for r in ok]
        dx = [float(r["dx_m"]) for r in ok]
        ax[2].plot(nav, dx, "o", label="fitted dx")
        lim = [0, max(nav + dx) * 1.1]
        ax[2].plot(lim, lim, "k--", lw=0.8, label="dx = navigation offset")
        ax[2].legend()
    else:
        ax[2].text(0.5, 0.5, "no pair with a rigid fit", ha="center", transform=ax[2].transAxes)
    ax[2].set_xlabel("navigation offset between reference pings [m]")
    ax[2].set_ylabel("fitted along-track shift dx [m]")
    ax[2].set_title("shared pings: shift = offset by construction")
    fig.tight_layout()
    fig.savefig(out, format="png", dpi=100)


if __name__ == "__main__":
    main()
