#!/usr/bin/python3
"""Plot of amm-sonar-motion's revisit mode: per pair of windows that image the
same seabed, the displacement and heading errors of the sonar's rigid fit and
of the DVL integrated between the two windows, against the time gap.

usage: plot_sonar_revisit.py PAIRS_CSV OUT_PNG
Run with /usr/bin/python3 (matplotlib); OUT_PNG may have any extension, the
format is always PNG.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def num(r, k):
    return float(r[k]) if r[k] != "" else None


def main():
    path, out = sys.argv[1], sys.argv[2]
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    fitted = [r for r in rows if r["ok"] == "1" and r["sonar_error_m"] != ""]
    others = [r for r in rows if r not in fitted and r["dvl_error_m"] != ""]
    for a, (s_key, d_key, unit, absval) in zip(
        ax,
        [
            ("sonar_error_m", "dvl_error_m", "displacement error [m]", False),
            ("sonar_heading_error_deg", "dvl_heading_error_deg", "|heading error| [deg]", True),
        ],
    ):
        f = (lambda x: abs(x)) if absval else (lambda x: x)
        if others:
            a.plot([num(r, "time_gap_s") for r in others], [f(num(r, d_key)) for r in others], "x", color="0.6",
                   label=f"DVL, pair not fitted ({len(others)})")
        if fitted:
            a.plot([num(r, "time_gap_s") for r in fitted], [f(num(r, d_key)) for r in fitted], "o", color="C3",
                   mfc="none", label=f"DVL accumulated ({len(fitted)} fitted pairs)")
            a.plot([num(r, "time_gap_s") for r in fitted], [f(num(r, s_key)) for r in fitted], "o", color="C0",
                   label="sonar rigid fit")
        a.set_yscale("log")
        a.set_xlabel("time gap between the windows [s]")
        a.set_ylabel(unit)
        a.grid(True, which="both", lw=0.3)
        a.legend(fontsize=8)
    ax[0].set_title("relative pose of window B in window A: error vs truth")
    ax[1].set_title("heading change error")
    fig.tight_layout()
    with open(out, "wb") as f:
        fig.savefig(f, format="png", dpi=110)


if __name__ == "__main__":
    main()
