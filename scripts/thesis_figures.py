#!/usr/bin/env python3
"""Regenerates the README's thesis-experiment figures ("Measured figures").

    scripts/thesis_figures.py [--seed S] [--seeds K] [--out DIR] [--bin build/bin]

Runs amm-experiment on every thesis INI (seeds S … S+K−1, no plots) and prints
one Markdown table row per case: median RMSE after the change of the static,
adaptive and oracle filters, the ratios of those medians, the learned ÷ true
effective variances of V and W (median and IQR); then the drift cases' final
biases, the median online s_V of case 1 at steps 100 … 400, and the exciting
controls' per-coefficient recovery. Everything it reports is read from the
experiments' summary.json and steps_adaptive.csv files; nothing is fixed here.
"""
import argparse, csv, json, os, statistics, subprocess, sys

CASES = [
    ("4.2 case 1 (a_Vv → 0.5)", "thesis_4_2_case1"),
    ("4.2 case 2 (a_Vv → 1.0)", "thesis_4_2_case2"),
    ("additive drift, learn_bias", "thesis_4_3_drift_additive"),
    ("multiplicative drift, learn_bias", "thesis_drift_multiplicative"),
    ("range noise 2 → 5 m", "thesis_sensor_noise_change"),
]


def run(bin_dir, ini, out, seed, seeds, extra=()):
    if not os.path.exists(os.path.join(out, "summary.json")):
        cmd = [os.path.join(bin_dir, "amm-experiment"), ini, "--out", out, "--seed", str(seed),
               "--seeds", str(seeds), "--no-plots", *extra]
        subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def ratio_cell(ev, c):
    r = ev[c]["ratio"]
    return f"{r['median']:.2f} ({r['q25']:.2f}–{r['q75']:.2f})"


def online_sv(out, seeds_dirs, steps=(100, 150, 250, 350, 400), v=3.0, w=0.1):
    per_step = {k: [] for k in steps}
    for d in seeds_dirs:
        with open(os.path.join(out, d, "steps_adaptive.csv")) as f:
            rows = {int(r["step"]): r for r in csv.DictReader(f)}
        for k in steps:
            r = rows[k]
            per_step[k].append(v * v * float(r["a_Vv"]) + w * w * float(r["a_Vw"]) + float(r["a_V1"]))
    return {k: statistics.median(x) for k, x in per_step.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out", default="out/thesis_figures")
    ap.add_argument("--bin", default="build/bin")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    print(f"seeds {a.seed}–{a.seed + a.seeds - 1}\n")
    print("| case | RMSE static / adaptive / oracle | adaptive ÷ static | adaptive ÷ oracle | s_V learned ÷ true (IQR) | s_W learned ÷ true (IQR) |")
    print("|---|---|---|---|---|---|")
    results = {}
    for label, name in CASES:
        out = os.path.join(a.out, f"{name}_s{a.seed}_k{a.seeds}")
        j = run(a.bin, os.path.join(root, "ini", name + ".ini"), out, a.seed, a.seeds)
        results[name] = (out, j)
        m = {k: j["modes"][k]["rmse_after_change"] for k in ("static", "adaptive", "oracle")}
        ev = j["effective_variance"]
        print(f"| {label} | {m['static']:.3f} / {m['adaptive']:.3f} / {m['oracle']:.3f} | "
              f"{m['adaptive'] / m['static']:.3f} | {m['adaptive'] / m['oracle']:.3f} | {ratio_cell(ev, 'V')} | {ratio_cell(ev, 'W')} |")
    print()
    for name in ("thesis_4_3_drift_additive", "thesis_drift_multiplicative"):
        _, j = results[name]
        pf, pt = j["params_final"], j["params_true_final"]
        print(f"{name}: b_V {pf['b_V']:.4f} (true {pt['b_V']:.4f}), b_W {pf['b_W']:.4f} (true {pt['b_W']:.4f})"
              if "b_V" in pf else f"{name}: no biases learned")
    out1, j1 = results["thesis_4_2_case1"]
    dirs = [f"seed_{s['seed']}" for s in j1["per_seed"]]
    sv = online_sv(out1, dirs)
    print("case 1 online median s_V at steps " + " / ".join(str(k) for k in sv) + ": " +
          " / ".join(f"{x:.2f}" for x in sv.values()) + " (true 4.55 from step 60)")
    out = os.path.join(a.out, f"exciting_controls_s{a.seed}_k{a.seeds}")
    j = run(a.bin, os.path.join(root, "ini", "exciting_controls.ini"), out, a.seed, a.seeds)
    names = ["a_Vv", "a_Vw", "a_V1", "a_Wv", "a_Ww", "a_W1"]
    rel = {n: statistics.median(s["params_final"][n] / s["params_true_final"][n] - 1 for s in j["per_seed"]) for n in names}
    print("exciting controls, median relative error of the learned coefficient: " +
          ", ".join(f"{n} {100 * rel[n]:+.0f} %" for n in names) +
          f"; s_V {100 * (j['effective_variance']['V']['ratio']['median'] - 1):+.0f} %, "
          f"s_W {100 * (j['effective_variance']['W']['ratio']['median'] - 1):+.0f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
