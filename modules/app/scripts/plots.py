#!/usr/bin/python3
"""The apps' figures (matplotlib, Debian's python3-matplotlib).

Usage: plots.py SPEC.json
SPEC is a JSON object whose "kind" picks the figure set:

  "experiment"  one seed of amm-experiment: error.png, params_V.png, params_W.png,
                weights.png, trajectory.png
      steps: {"static": csv, "adaptive": csv, "oracle": csv}, dead_reckoning: csv,
      true_params: csv, change_step: int|null, a_min: float, op: [v, w],
      beacons: [[x, y], ...], title: str, out: {name: path},
      channels: ["V", "W"], coefficients: ["v", "w", "1"]  (optional; the odometry
      model of the laser world: X, Y, P and t, r, 1, with params_X/Y/P.png)
      With side-scan landmarks also map.png: landmarks: csv (the adaptive
      filter's map: x, y, created_step, observations), revisits: csv (its revisit
      fits: step, earlier_step, inliers), swath_m: float (ground swath per side)
  "run"         amm-localize / amm-calibrate: trajectory.png (and error.png with truth)
      steps: csv, dead_reckoning: csv|null, beacons, title, out
  "em_trace"    amm-calibrate: em_trace.png (log-evidence and parameters per filter pass)
      trace: csv, best_iteration: int, a_min: float, title, out
  "waterfall"   amm-sonar-view: a side-scan waterfall with axes, resampled to screen size
      image: png (one row per ping, port left), half_width_m: float, x_label: str,
      pings: int, t0_s, t1_s: float, title, out: {name: path} (one)
  "sweep"       amm-sweep --merge: one sweep_<KEY>.png per swept key (each mode's RMSE
                after the change against the key's values: median and quartiles)
      keys: [{key: str, values: [str], png: name, modes: {mode: [{median, q25, q75}]}}],
      title, out

Every output path is a staged temporary name: the format is given explicitly.
"""
import csv
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

COLORS = {"static": "tab:red", "adaptive": "tab:blue", "oracle": "tab:green", "estimate": "tab:blue",
          "dead reckoning": "tab:gray", "truth": "black"}


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {k: [] for k in rows[0].keys()} if rows else {}
    for r in rows:
        for k, v in r.items():
            try:
                cols[k].append(float(v))
            except (TypeError, ValueError):
                cols[k].append(float("nan"))
    return cols


def mark_change(ax, change, label=True):
    if change:
        ax.axvline(change, color="gray", linestyle=":", linewidth=1.2)
        if label:
            ax.annotate("change at step %d" % change, xy=(change, 1), xycoords=("data", "axes fraction"),
                        xytext=(3, -12), textcoords="offset points", fontsize=8, color="dimgray")


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


def finite(xs):
    return [x for x in xs if x == x and not math.isinf(x)]


def error_figure(runs, dr, change, title, path):
    """The filters on their own axis; dead reckoning, often 100x larger, below on its own."""
    rows = 2 if dr else 1
    fig, axes = plt.subplots(rows, 1, figsize=(9, 5.5 if dr else 4), sharex=True,
                             gridspec_kw={"height_ratios": [3, 1]} if dr else None, squeeze=False)
    ax = axes[0][0]
    for m, r in runs.items():
        ax.plot(r["step"], r["err_xy"], label=m, color=COLORS.get(m), linewidth=1)
    mark_change(ax, change)
    ax.set_ylabel("position error [m]")
    ax.set_title("Localisation error - " + title)
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right")
    if dr:
        ax2 = axes[1][0]
        ax2.plot(dr["step"], dr["err_xy"], color=COLORS["dead reckoning"], linestyle="--", label="dead reckoning")
        mark_change(ax2, change, label=False)
        ax2.set_ylabel("error [m]")
        ax2.set_ylim(bottom=0)
        ax2.legend(loc="upper left", fontsize=8)
    axes[-1][0].set_xlabel("step")
    save(fig, path)


def params_figure(adaptive, truth, channel, coefs, change, a_min, op, title, path):
    """Top: the channel's effective variance at the operating point (what the data
    determine), learned vs true. Bottom: the coefficients in use, log scale, floor marked."""
    v, w = op
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    names = ["a_%s%s" % (channel, k) for k in coefs if ("a_%s%s" % (channel, k)) in adaptive]
    k1, k2, k0 = ["a_%s%s" % (channel, k) for k in coefs]

    def eff(cols):
        return [v * v * a + w * w * b + c for a, b, c in zip(cols[k1], cols[k2], cols[k0])]

    if all(k in adaptive for k in (k1, k2, k0)):
        ax1.plot(adaptive["step"], eff(adaptive), color="tab:blue", label="learned")
    if all(k in truth for k in (k1, k2, k0)):
        ax1.plot(truth["step"], eff(truth), color="black", linewidth=0.9, label="true")
        # the band within which the learned variance counts as adapted (±25 %)
        t = eff(truth)
        ax1.fill_between(truth["step"], [0.75 * x for x in t], [1.25 * x for x in t], color="black", alpha=0.08,
                         label="true ±25 %")
    mark_change(ax1, change)
    ax1.set_ylabel("s_%s(%s=%.3g, %s=%.3g)" % (channel, coefs[0], v, coefs[1], w))
    ax1.set_title("Motion noise of %s - %s" % (channel, title))
    ax1.set_ylim(bottom=0)
    ax1.legend(fontsize=8, loc="upper left")
    for n, style in zip(names, ("-", "--", ":")):
        vals = adaptive[n]
        if not finite(vals):
            continue
        ax2.plot(adaptive["step"], vals, style, color="tab:blue", label=n + " learned")
        if n in truth and any(x > 0 for x in finite(truth[n])):
            ax2.plot(truth["step"], truth[n], style, color="black", linewidth=0.8, label=n + " true")
    shown = [x for n in names for x in finite(adaptive[n])]
    if a_min and shown and min(shown) < 100 * a_min:  # the floor only where a coefficient comes near it
        ax2.axhline(a_min, color="tab:red", linestyle="-.", linewidth=0.8, label="floor a_min")
    elif a_min:
        ax2.annotate("floor a_min = %g (far below)" % a_min, xy=(0.01, 0.02), xycoords="axes fraction", fontsize=7,
                     color="tab:red")
    mark_change(ax2, change, label=False)
    ax2.set_yscale("log")
    ax2.set_xlabel("step")
    ax2.set_ylabel("coefficient (log)")
    ax2.legend(fontsize=7, ncol=3, loc="lower right")
    save(fig, path)


def rolling_median(xs, half=7):
    out = []
    for i in range(len(xs)):
        w = sorted(x for x in xs[max(0, i - half):i + half + 1] if x == x)
        out.append(w[len(w) // 2] if w else float("nan"))
    return out


def ess_figure(runs, change, title, path):
    """ESS per step is noisy (resampling resets it): each mode's rolling median
    over 15 steps, the raw values faint behind it."""
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for m, r in runs.items():
        ax.plot(r["step"], r["ess"], color=COLORS.get(m), linewidth=0.5, alpha=0.25)
        ax.plot(r["step"], rolling_median(r["ess"]), label=m + " (median of 15 steps)", color=COLORS.get(m),
                linewidth=1.6)
    mark_change(ax, change)
    ax.set_xlabel("step")
    ax.set_ylabel("effective sample size (before resampling)")
    ax.set_ylim(bottom=0)
    ax.set_title("Particle weights - " + title)
    ax.legend(loc="lower right")
    save(fig, path)


def trajectory_figure(estimates, dr, beacons, title, path):
    fig, ax = plt.subplots(figsize=(7, 7))
    truth_done = False
    for name, r in estimates.items():
        if not truth_done and "true_x" in r and finite(r["true_x"]):
            ax.plot(r["true_x"], r["true_y"], color=COLORS["truth"], linewidth=1.4, label="truth")
            truth_done = True
        ax.plot(r["est_x"], r["est_y"], color=COLORS.get(name, "tab:blue"), linewidth=0.9, label=name)
    if dr:
        ax.plot(dr["est_x"], dr["est_y"], color=COLORS["dead reckoning"], linestyle="--", linewidth=0.9,
                label="dead reckoning")
    if beacons:
        ax.plot([b[0] for b in beacons], [b[1] for b in beacons], "^", color="tab:orange", markersize=8,
                label="beacons")
    first = next(iter(estimates.values()))
    ax.plot(first["est_x"][:1], first["est_y"][:1], "o", color="black", markersize=4, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Trajectory - " + title)
    ax.legend(fontsize=8, loc="best")
    save(fig, path)


def map_figure(runs, dr, landmarks, revisits, swath, title, path):
    """True path with the seabed each side images (port blue, starboard orange:
    darker where imaged more than once), dead reckoning, the adaptive estimate,
    the adaptive filter's landmarks (filled: measured again after they were made)
    and its revisit fits (a segment from the true position at the earlier window
    to the one at the new window: where the track was tied back)."""
    from matplotlib.collections import PolyCollection
    r = runs["adaptive"]
    x, y, yaw = r["true_x"], r["true_y"], r["true_yaw"]
    fig, ax = plt.subplots(figsize=(10, 8))
    for side, color, label in ((1.0, "tab:blue", "port swath"), (-1.0, "tab:orange", "starboard swath")):
        quads = []
        for k in range(1, len(x)):
            n0 = (-math.sin(yaw[k - 1]) * side, math.cos(yaw[k - 1]) * side)
            n1 = (-math.sin(yaw[k]) * side, math.cos(yaw[k]) * side)
            quads.append([(x[k - 1], y[k - 1]), (x[k], y[k]), (x[k] + swath * n1[0], y[k] + swath * n1[1]),
                          (x[k - 1] + swath * n0[0], y[k - 1] + swath * n0[1])])
        ax.add_collection(PolyCollection(quads, facecolors=color, edgecolors="none", alpha=0.06))
        ax.plot([], [], "s", color=color, alpha=0.4, label=label)
    ax.plot(x, y, color=COLORS["truth"], linewidth=1.3, label="truth")
    if dr:
        ax.plot(dr["est_x"], dr["est_y"], color=COLORS["dead reckoning"], linestyle="--", linewidth=0.9,
                label="dead reckoning")
    ax.plot(r["est_x"], r["est_y"], color=COLORS["adaptive"], linewidth=0.9, label="adaptive")
    if landmarks and landmarks.get("x"):
        seen = [i for i, o in enumerate(landmarks["observations"]) if o > 0]
        once = [i for i, o in enumerate(landmarks["observations"]) if o == 0]
        ax.plot([landmarks["x"][i] for i in once], [landmarks["y"][i] for i in once], ".", color="tab:purple",
                markersize=2, alpha=0.5, label="landmarks (%d)" % len(once))
        ax.plot([landmarks["x"][i] for i in seen], [landmarks["y"][i] for i in seen], "o", color="tab:red",
                markersize=3, label="landmarks measured again (%d)" % len(seen))
    if revisits and revisits.get("step"):
        for k, (s, e) in enumerate(zip(revisits["step"], revisits["earlier_step"])):
            s, e = int(s) - 1, int(e) - 1  # rows hold steps 1, 2, ...
            if 0 <= e and s < len(x):
                ax.plot([x[e], x[s]], [y[e], y[s]], "-", color="tab:green", linewidth=2.5, alpha=0.8,
                        label="revisit fits (%d)" % len(revisits["step"]) if k == 0 else None)
                ax.plot([x[s]], [y[s]], "x", color="tab:green", markersize=6)
    ax.plot(x[:1], y[:1], "o", color="black", markersize=4, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Map - " + title)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save(fig, path)


def em_trace_figure(trace, best, a_min, title, path):
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    it = trace["iteration"]
    ax1.plot(it, trace["log_evidence"], "o-", color="tab:blue")
    if best is not None and best < len(it):
        ax1.plot([it[best]], [trace["log_evidence"][best]], "*", color="tab:red", markersize=14, label="kept")
        ax1.legend(loc="lower right")
    ax1.set_ylabel("log-evidence")
    ax1.set_title("Batch EM - " + title)
    names = [n for n in trace if n.startswith(("a_", "b_"))]
    coeffs = [n for n in names if n.startswith("a_")]
    shown_vals = [x for n in coeffs for x in finite(trace[n]) if x > 0]
    bottom = min(shown_vals) / 3 if shown_vals else None
    for j, n in enumerate(coeffs):
        vals = trace[n]
        line, = ax2.plot(it, vals, "o-", markersize=3, label=n)
        # 90 % intervals where the pass's standard error is finite (se_<name>, the
        # observed information), side by side; on the log scale an interval reaching
        # below zero is drawn down to the bottom of the plot.
        se = trace.get("se_" + n)
        if se and bottom:
            pts = [(i, v, s) for i, v, s in zip(it, vals, se) if s == s and not math.isinf(s) and v == v]
            if pts:
                dx = 0.08 * (j - (len(coeffs) - 1) / 2)
                xs = [i + dx for i, _, _ in pts]
                lo = [max(v - 1.645 * s, bottom) for _, v, s in pts]
                hi = [min(v + 1.645 * s, 30 * max(shown_vals)) for _, v, s in pts]
                ax2.vlines(xs, lo, hi, color=line.get_color(), alpha=0.45, linewidth=1.5)
    if bottom:
        ax2.set_ylim(bottom=bottom)
    shown = [x for n in names if n.startswith("a_") for x in finite(trace[n])]
    if a_min and shown and min(shown) < 100 * a_min:
        ax2.axhline(a_min, color="tab:red", linestyle="-.", linewidth=0.8, label="floor a_min")
    ax2.set_yscale("log")
    ax2.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax2.set_xlabel("filter pass")
    ax2.set_ylabel("variance coefficient (log)\nbars: 90 % interval")
    ax2.legend(fontsize=7, ncol=3)
    save(fig, path)


def waterfall_figure(spec, path):
    """Rows are pings (time runs down), columns across track: port to the left of
    nadir, starboard to the right; matplotlib resamples the image to the figure."""
    import matplotlib.image as mpimg
    img = mpimg.imread(spec["image"])
    w = spec["half_width_m"]
    n = spec["pings"]
    fig, ax = plt.subplots(figsize=(8, 9))
    ax.imshow(img, cmap="gray" if img.ndim == 2 else None, aspect="auto", extent=(-w, w, n - 0.5, -0.5),
              interpolation="antialiased")
    ax.axvline(0, color="yellow", linewidth=0.5, alpha=0.5)
    ax.set_xlabel(spec.get("x_label", "across track [m]"))
    ax.set_ylabel("ping")
    for x, label in ((-w / 2, "port"), (w / 2, "starboard")):
        ax.text(x, -0.5, label, ha="center", va="bottom", fontsize=10, fontweight="bold",
                transform=ax.transData, clip_on=False)
    t0, t1 = spec.get("t0_s"), spec.get("t1_s")
    if t0 is not None and t1 is not None and n > 1:
        sec = ax.secondary_yaxis("right", functions=(lambda p: (p / (n - 1)) * (t1 - t0),
                                                      lambda t: t / (t1 - t0) * (n - 1) if t1 > t0 else t))
        sec.set_ylabel("time since the first ping [s]")
    ax.set_title(spec.get("title", ""), pad=18)
    save(fig, path)


def sweep_figure(k, title, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    labels = k["values"]
    try:
        xs = [float(v) for v in labels]
        numeric = len(set(xs)) == len(xs)
    except ValueError:
        numeric = False
    if not numeric:
        xs = list(range(len(labels)))
    for m, series in k.get("modes", {}).items():
        med = [s["median"] if s["median"] is not None else float("nan") for s in series]
        lo = [s["q25"] if s["q25"] is not None else float("nan") for s in series]
        hi = [s["q75"] if s["q75"] is not None else float("nan") for s in series]
        ax.plot(xs, med, marker="o", color=COLORS.get(m), label=m)
        ax.fill_between(xs, lo, hi, color=COLORS.get(m), alpha=0.15, linewidth=0)
    ax.set_xticks(xs)
    ax.set_xticklabels(labels)
    if numeric and min(xs) > 0 and max(xs) / min(xs) >= 20:
        ax.set_xscale("log")
        ax.set_xticks(xs)
        ax.set_xticklabels(labels)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel(k["key"])
    ax.set_ylabel("RMSE after the change [m]")
    ax.set_title(title + ": median and quartiles over runs", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)


def main():
    spec = json.load(open(sys.argv[1]))
    kind = spec["kind"]
    out = spec["out"]
    title = spec.get("title", "")
    if kind == "experiment":
        runs = {m: read(p) for m, p in spec["steps"].items()}
        dr = read(spec["dead_reckoning"]) if spec.get("dead_reckoning") else None
        truth = read(spec["true_params"])
        change = spec.get("change_step")
        error_figure(runs, dr, change, title, out["error.png"])
        coefs = spec.get("coefficients", ["v", "w", "1"])
        for ch in spec.get("channels", ["V", "W"]):
            params_figure(runs["adaptive"], truth, ch, coefs, change, spec.get("a_min"), spec.get("op", [0, 0]), title,
                          out["params_%s.png" % ch])
        ess_figure(runs, change, title, out["weights.png"])
        trajectory_figure(runs, dr, spec.get("beacons"), title, out["trajectory.png"])
        if "map.png" in out:
            lm = read(spec["landmarks"]) if spec.get("landmarks") else None
            rv = read(spec["revisits"]) if spec.get("revisits") else None
            map_figure(runs, dr, lm, rv, spec.get("swath_m", 0), title, out["map.png"])
    elif kind == "run":
        r = read(spec["steps"])
        dr = read(spec["dead_reckoning"]) if spec.get("dead_reckoning") else None
        trajectory_figure({"estimate": r}, dr, spec.get("beacons"), title, out["trajectory.png"])
        if "error.png" in out:
            error_figure({"estimate": r}, dr, None, title, out["error.png"])
    elif kind == "em_trace":
        em_trace_figure(read(spec["trace"]), spec.get("best_iteration"), spec.get("a_min"), title, out["em_trace.png"])
    elif kind == "sweep":
        for k in spec["keys"]:
            sweep_figure(k, title, out[k["png"]])
    elif kind == "waterfall":
        waterfall_figure(spec, next(iter(out.values())))
    else:
        raise SystemExit("plots.py: unknown kind " + kind)


if __name__ == "__main__":
    main()
