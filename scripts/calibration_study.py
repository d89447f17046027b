#!/usr/bin/python3
"""How honest are amm-calibrate's standard errors? Simulate K seeds of one
world with constant true noise, calibrate each, then per learned coefficient
and per channel's variance at the operating point:

  rms error       of the estimates against the simulator's truth
  sd, median se   the spread of the estimates and the median reported
                  standard error (observed information; finite ones only)
  cover           seeds whose 90 % interval (estimate ± 1.645 se) holds the
                  truth, among the seeds with a finite se; `no se` counts the
                  others (the information was not positive there)
  complete cover  the same with the complete-data standard errors
  determined      the same among the seeds whose estimate the report calls
                  determined
  conditional se  the same among the seeds whose standard error is
                  conditional on coefficients held at their estimates (the
                  information was indefinite; docs/em.md#observed-information)
  CRB             Cramér–Rao bound: √ of the diagonal of the inverse of the
                  mean information matrix over the seeds (summary.json
                  identifiability.<channel>.information, in the order of
                  information_order, taken at each seed's
                  estimate); ratio = rms error ÷ CRB; `wide` when the bound is
                  wider than ±30 % of the truth

Writes study.json, study.md (the table) and study.png (each seed's estimate
and interval against the truth). Run by scripts/calibration-study.sh (see
there for the options).
"""
import argparse
import concurrent.futures
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

Z90 = 1.6449


def run_seed(a, seed, work):
    sim = os.path.join(work, f"sim{seed}")
    cal = os.path.join(work, f"cal{seed}")
    sets_sim = sum((["--set", s] for s in a.set_sim), [])
    sets_cal = sum((["--set", s] for s in a.set_cal), [])
    cmd = [os.path.join(a.build, "bin", "amm-simulate"), a.ini, "--out", sim, "--seed", str(seed)] + sets_sim
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"seed {seed}: amm-simulate failed: {r.stderr.strip()}")
    cmd = [os.path.join(a.build, "bin", "amm-calibrate"), a.ini, "--rawlog", os.path.join(sim, "simulation.rawlog"),
           "--map", os.path.join(sim, "map.ini"), "--ground-truth", os.path.join(sim, "ground_truth.tum"),
           "--out", cal, "--seed", str(seed), "--no-plots"] + sets_cal
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"seed {seed}: amm-calibrate failed: {r.stderr.strip()}")
    with open(os.path.join(cal, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(sim, "true_params.csv")) as f:
        rows = list(csv.DictReader(f))
    return seed, summary, rows


def true_noise(seed, rows, names):
    truth = {n: float(rows[0][n]) for n in names}
    for r in rows:
        for n in names:
            if float(r[n]) != truth[n]:
                raise RuntimeError(f"seed {seed}: the true {n} changes during the mission (step {r['step']}); "
                                   "a calibration study needs constant noise (remove [changes])")
    return truth


def quartiles(x):
    if not x:
        return None
    q = np.percentile(x, [25, 50, 75])
    return [float(v) for v in q]


def cramer_rao(mean_info, r, rel_tol=1e-6):
    """√diag of the inverse information for (a_v, a_w, a_1) and √(rᵀ I⁺ r) for the
    variance at regressor r; NaN for what the pooled information does not determine
    (eigenvalues of the unit-diagonal form below rel_tol: e.g. constant controls,
    where only the variance at the operating point is determined)."""
    d = np.sqrt(np.clip(np.diag(mean_info), 0, None))
    if np.any(d <= 0):
        return [math.nan] * 4
    scaled = mean_info / np.outer(d, d)
    lam, U = np.linalg.eigh(scaled)
    keep = lam > rel_tol * lam.max()
    pinv = (U[:, keep] / lam[keep]) @ U[:, keep].T
    cov = pinv / np.outer(d, d)
    out = []
    for f in list(np.eye(3)) + [r]:
        fs = f / d
        null = U[:, ~keep]
        determined = null.shape[1] == 0 or np.linalg.norm(null.T @ fs) <= 1e-6 * np.linalg.norm(fs)
        out.append(float(np.sqrt(f @ cov @ f)) if determined else math.nan)
    return out


def analyse(results):
    """The table rows, and per row name its per-seed series: seeds, (estimate,
    truth) pairs, standard errors (None: not finite), complete-data ones and
    determined flags."""
    table, series = [], {}
    channels = results[0][1]["identifiability"].keys()
    for ch in channels:
        coeffs = results[0][1]["identifiability"][ch]["information_order"][:3]  # (a_cv, a_cw, a_c1)
        info, ops = [], []
        per = {n: {"seed": [s for s, _, _ in results], "est": [], "se": [], "cse": [], "det": [], "cond": []}
               for n in coeffs + ["s_" + ch]}
        series.update(per)
        for seed, summary, rows in results:
            idf = summary["identifiability"][ch]
            truth = true_noise(seed, rows, coeffs)
            info.append(np.array(idf["information"])[:3, :3])
            for n in coeffs:
                c = idf["coefficients"][n]
                p = per[n]
                p["est"].append((c["value"], truth[n]))
                p["se"].append(c["std_error"])
                p["cse"].append(c["complete_data_std_error"])
                p["det"].append(c["determined"])
                p["cond"].append(bool(c.get("std_error_conditional_on")))
            op = idf["operating_point"]
            reg = [k for k in op if k not in ("variance", "std_error", "complete_data_std_error", "determined",
                                              "std_error_conditional_on")]
            r1, r2 = op[reg[0]], op[reg[1]]
            s_true = truth[coeffs[0]] * r1 * r1 + truth[coeffs[1]] * r2 * r2 + truth[coeffs[2]]
            ops.append([r1 * r1, r2 * r2, 1.0])
            p = per["s_" + ch]
            p["est"].append((op["variance"], s_true))
            p["se"].append(op["std_error"])
            p["cse"].append(op["complete_data_std_error"])
            p["det"].append(op["determined"])
            p["cond"].append(bool(op.get("std_error_conditional_on")))
        crb = cramer_rao(np.mean(info, axis=0), np.median(np.array(ops), axis=0))
        for k, n in enumerate(coeffs + ["s_" + ch]):
            p = per[n]
            err = [e - t for e, t in p["est"]]
            finite = [(e, t, s) for (e, t), s in zip(p["est"], p["se"]) if s is not None]
            cover = sum(abs(e - t) <= Z90 * s for e, t, s in finite)
            ccover = sum(abs(e - t) <= Z90 * s for (e, t), s in zip(p["est"], p["cse"]) if s is not None)
            det = [(e, t, s) for (e, t), s, d in zip(p["est"], p["se"], p["det"]) if d]
            dcover = sum(abs(e - t) <= Z90 * s for e, t, s in det)
            cond = [(e, t, s) for (e, t), s, c in zip(p["est"], p["se"], p["cond"]) if c]
            condcover = sum(abs(e - t) <= Z90 * s for e, t, s in cond)
            rms = float(np.sqrt(np.mean(np.square(err))))
            truth_k = float(np.median([t for _, t in p["est"]]))
            row = {"name": n, "truth": truth_k, "seeds": len(err),
                   "estimate_quartiles": quartiles([e for e, _ in p["est"]]), "rms_error": rms,
                   "sd": float(np.std([e for e, _ in p["est"]], ddof=1)),
                   "median_std_error": float(np.median([s for *_, s in finite])) if finite else None,
                   "seeds_with_std_error": len(finite), "cover": cover, "complete_data_cover": ccover,
                   "determined": len(det), "determined_cover": dcover,
                   "conditional": len(cond), "conditional_cover": condcover}
            if math.isfinite(crb[k]):
                row["crb"] = float(crb[k])
                row["rms_over_crb"] = rms / float(crb[k])
                row["crb_wider_than_30_percent"] = bool(crb[k] > 0.3 * truth_k)
            table.append(row)
    return table, series


def figure(series, table, path):
    """study.png: per coefficient and variance, each seed's estimate with its 90 %
    interval (grey where the interval misses the truth; a red × where there is no
    finite standard error; hollow where it is conditional) against the truth."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    rows = [r["name"] for r in table]
    cols = 2
    fig, axes = plt.subplots((len(rows) + cols - 1) // cols, cols, figsize=(11, 2.3 * ((len(rows) + 1) // cols)),
                             squeeze=False)
    by_name = {r["name"]: r for r in table}
    for ax, name in zip(axes.flat, rows):
        p = series[name]
        est = [e for e, _ in p["est"]]
        truth = by_name[name]["truth"]  # the line drawn: the median over seeds of each seed's truth
        for x, (v, t), s, c in zip(p["seed"], p["est"], p["se"], p["cond"]):
            if s is None:
                ax.plot([x], [v], "x", color="tab:red", markersize=5)
            else:
                hit = abs(v - t) <= Z90 * s  # against the seed's own truth, as the table counts
                ax.errorbar([x], [v], yerr=[[Z90 * s]], fmt="o", markersize=4 if c else 3,
                            markerfacecolor="white" if c else None,
                            color="tab:blue" if hit else "tab:gray", elinewidth=1)
        ax.axhline(truth, color="black", linewidth=1)
        r = by_name[name]
        cond = f", {r['conditional']} conditional (hollow)" if r["conditional"] else ""
        ax.set_title(f"{name}: {r['cover']}/{r['seeds_with_std_error']} intervals hold the truth, "
                     f"{r['seeds'] - r['seeds_with_std_error']} without se{cond}", fontsize=9)
        lo, hi = min(est + [truth]), max(est + [truth])
        pad = 0.5 * (hi - lo) if hi > lo else abs(truth) * 0.5 + 1e-9
        ax.set_ylim(lo - pad, hi + pad)
        ax.tick_params(labelsize=8)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    for ax in list(axes.flat)[len(rows):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("seed", fontsize=8)
    fig.suptitle("amm-calibrate: estimates and 90 % intervals per seed (black: truth; red ×: no finite se; hollow: conditional se)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}"


def markdown(table):
    out = ["| | truth | rms error | sd | median se | cover (90 %) | no se | complete-data cover | "
           "determined: cover | conditional se: cover | CRB | rms ÷ CRB |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table:
        n = r["seeds"]
        crb = fmt(r.get("crb")) + (" (wide)" if r.get("crb_wider_than_30_percent") else "")
        out.append(f"| {r['name']} | {fmt(r['truth'])} | {fmt(r['rms_error'])} | {fmt(r['sd'])} | "
                   f"{fmt(r['median_std_error'])} | {r['cover']}/{r['seeds_with_std_error']} | "
                   f"{n - r['seeds_with_std_error']} | {r['complete_data_cover']}/{n} | "
                   f"{r['determined_cover']}/{r['determined']} | {r['conditional_cover']}/{r['conditional']} | "
                   f"{crb} | {fmt(r.get('rms_over_crb'), 2)} |")
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ini", required=True)
    p.add_argument("--build", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--set-sim", action="append", default=[])
    p.add_argument("--set-cal", action="append", default=[])
    a = p.parse_args()
    parent = os.path.dirname(os.path.abspath(a.out)) or "."
    os.makedirs(parent, exist_ok=True)
    work = tempfile.mkdtemp(prefix=".calibration-study.", dir=parent)
    seeds = list(range(a.first_seed, a.first_seed + a.seeds))
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            results = sorted(ex.map(lambda s: run_seed(a, s, work), seeds), key=lambda r: r[0])
        table, series = analyse(results)
        study = {"ini": a.ini, "seeds": seeds, "set_sim": a.set_sim, "set_cal": a.set_cal, "interval": 0.9,
                 "table": table}
        with open(os.path.join(work, "study.json"), "w") as f:
            json.dump(study, f, indent=1)
        md = markdown(table)
        with open(os.path.join(work, "study.md"), "w") as f:
            f.write(md + "\n")
        figure(series, table, os.path.join(work, "study.png"))
    except Exception as e:
        shutil.rmtree(work, ignore_errors=True)
        print(f"calibration-study: error: {e}", file=sys.stderr)
        return 1
    if os.path.exists(a.out):
        shutil.rmtree(a.out)
    os.rename(work, a.out)
    print(md)
    print(f"calibration-study: {len(seeds)} seeds; per-seed outputs, study.json, study.md and study.png in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
