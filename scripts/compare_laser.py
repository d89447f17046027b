#!/usr/bin/env python3
"""Issue 12: our laser localisation and calibration side by side with MRPT's pf-localization.

Two parts (scripts/compare-laser.sh runs them):

  world  The simulated laser world (ini/laser_world.ini), seeds S..S+K-1: amm-simulate,
         amm-calibrate --calibrated-rawlog (batch EM of the odometry noise; the rawlog with every
         CActionRobotMovement2D recomputed with the learned noise fitted to MRPT's mmGaussian), then
         MRPT's pf-localization on the simulated rawlog (the noise recorded in it: MRPT's default)
         and on calibrated.rawlog (the learned noise), same map, likelihood, decimation, particle
         count and start box; RMSE of each against the ground truth.
  demo   MRPT's localization_demo.rawlog + localization_demo.simplemap.gz: amm-localize
         (ini/laser_localization_demo.ini, its [MetricMap*] sections those of MRPT's
         localization_demo.ini) for R seeds, and pf-localization R times (a) from the same start box
         with the same particle count (init_PDF_mode = 1: uniform over the box, like ours;
         adaptiveSampleSize = 0) and (b) with its shipped configuration (40 000 particles uniform over
         the box's free cells, KLD); the median distance between our trajectory and each of
         pf-localization's after both have converged (from step 10 of 37), each one's time per step;
         amm-calibrate on the demo and pf-localization on its calibrated.rawlog.

pf-localization does not run its filter on the rawlog's first (action, observation) pair
(MonteCarloLocalization_App: no PF step at step 0) and prints the initial PDF instead: its line j
(j >= 1) is the estimate after pair j, i.e. of the pose x_{j+1}; its start box is therefore centred
on x_1 in the simulated world. pf-localization has no seed: its runs are repetitions.

Writes OUT/comparison.md, OUT/comparison.json and every run under OUT/.
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import time

MRPT = "/usr/share/mrpt"
NUM = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?nan|[-+]?inf)"
PDF_RE = re.compile(r"PDF estimation: \(" + NUM + "," + NUM + "," + NUM + r"deg\)")


class Failure(Exception):
    pass


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def run(argv, cwd, log, timeout=3600):
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    t0 = time.monotonic()
    with open(log + ".stdout.txt", "w") as so, open(log + ".stderr.txt", "w") as se:
        p = subprocess.run(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=so, stderr=se, env=env, timeout=timeout)
    if p.returncode != 0:
        tail = open(log + ".stderr.txt", errors="replace").read().strip().splitlines()[-5:]
        raise Failure(f"{' '.join(argv)} exited with {p.returncode}:\n  " + "\n  ".join(tail))
    return time.monotonic() - t0


def tum(path):
    out = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        t, x, y, _, _, _, qz, qw = map(float, line.split())
        out.append((t, x, y, 2 * math.atan2(qz, qw)))
    return out


def pf_estimates(stdout):
    est = [tuple(float(v) for v in m.groups()) for m in PDF_RE.finditer(open(stdout, errors="replace").read())]
    if not est:
        raise Failure(f"{stdout}: no 'PDF estimation: (x,y,phideg)' lines (pf-localization output format changed?)")
    return [(x, y, math.radians(p)) for x, y, p in est]


def pf_time_per_step(logdir):
    f = [os.path.join(logdir, d, "exec_times.txt") for d in os.listdir(logdir) if d.startswith("LOG_")]
    t = [float(v) for p in f if os.path.exists(p) for v in open(p).read().split()]
    return statistics.mean(t) if t else float("nan")


def mrpt_sections(ini_path):
    """The [MetricMap*] sections of an INI file, as text."""
    out, keep = [], False
    for line in open(ini_path):
        m = re.match(r"\s*\[([^\]]+)\]", line)
        if m:
            keep = m.group(1).startswith("MetricMap")
        if keep:
            out.append(line.rstrip("\n"))
    return "\n".join(out) + "\n"


def pf_ini(path, *, map_file, rawlog, logdir, particles, box, mrpt_maps, adaptive=False, free_cells=False):
    """A pf-localization configuration: our map sections (or a shipped file's), the start box, particles."""
    (x0, x1, y0, y1, a0, a1) = box
    text = f"""[KLD_options]
KLD_binSize_PHI_deg=10
KLD_binSize_XY=0.10
KLD_delta=0.01
KLD_epsilon=0.01
KLD_maxSampleSize=40000
KLD_minSampleSize=150
KLD_minSamplesPerBin=0

[PF_options]
PF_algorithm=0
resamplingMethod=0
adaptiveSampleSize={1 if adaptive else 0}
pfAuxFilterOptimal_MaximumSearchSamples=10
BETA=0.5
sampleSize=1

[LocalizationExperiment]
map_file={map_file}
rawlog_file={rawlog}
logOutput_dir={logdir}/LOG
3DSceneFrequency=-1
experimentRepetitions=1
particles_count={particles}
init_PDF_mode={0 if free_cells else 1}
init_PDF_min_x={x0}
init_PDF_max_x={x1}
init_PDF_min_y={y0}
init_PDF_max_y={y1}
init_PDF_min_yaw_deg={a0}
init_PDF_max_yaw_deg={a1}
SHOW_PROGRESS_3D_REAL_TIME=false
SAVE_STATS_ONLY=false

{mrpt_maps}"""
    open(path, "w").write(text)


def run_pf(ini, rundir):
    os.makedirs(rundir, exist_ok=True)
    wall = run(["pf-localization", ini], rundir, os.path.join(rundir, "pf"))
    est = pf_estimates(os.path.join(rundir, "pf.stdout.txt"))
    per_step = pf_time_per_step(rundir)
    for d in os.listdir(rundir):  # particle dumps and 3D scenes: not needed
        if d.startswith("LOG_"):
            for sub in ("particles", "3D"):
                shutil.rmtree(os.path.join(rundir, d, sub), ignore_errors=True)
    return est, per_step, wall


def rmse_xy(est, truth):
    e = [math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(est, truth)]
    return math.sqrt(sum(x * x for x in e) / len(e))


def quart(v):
    v = sorted(x for x in v if x is not None and not math.isnan(x))
    if not v:
        return (float("nan"),) * 3
    q = statistics.quantiles(v, n=4, method="inclusive") if len(v) > 1 else [v[0]] * 3
    return q[1], q[0], q[2]


def world(a, out, report):
    ini = os.path.join(a.root, "ini", "laser_world.ini")
    maps = mrpt_sections(ini)
    rows = []
    for s in range(a.first_seed, a.first_seed + a.seeds):
        d = os.path.join(out, "world", f"seed_{s}")
        os.makedirs(d, exist_ok=True)
        sim, cal = os.path.join(d, "sim"), os.path.join(d, "cal")
        run([a.bin + "amm-simulate", ini, "--out", sim, "--seed", str(s)], d, os.path.join(d, "simulate"))
        run([a.bin + "amm-calibrate", ini, "--rawlog", sim + "/simulation.rawlog", "--ground-truth",
             sim + "/ground_truth.tum", "--out", cal, "--seed", str(s), "--calibrated-rawlog"], d,
            os.path.join(d, "calibrate"))
        truth = [(x, y, t) for _, x, y, t in tum(sim + "/ground_truth.tum")]  # x_0 .. x_T
        x1 = truth[1]
        box = (x1[0] - 0.1, x1[0] + 0.1, x1[1] - 0.1, x1[1] + 0.1, math.degrees(x1[2]) - 3, math.degrees(x1[2]) + 3)
        res = {"seed": s}
        for variant, rawlog in (("default", sim + "/simulation.rawlog"), ("learned", cal + "/calibrated.rawlog")):
            rd = os.path.join(d, "pf_" + variant)
            os.makedirs(rd, exist_ok=True)
            pf_ini(os.path.join(rd, "pf.ini"), map_file=sim + "/map.gridmap.gz", rawlog=rawlog, logdir=rd,
                   particles=a.particles, box=box, mrpt_maps=maps)
            est, per_step, _ = run_pf(os.path.join(rd, "pf.ini"), rd)
            # line j >= 1: estimate of x_{j+1}
            res["pf_" + variant] = rmse_xy(est[1:], truth[2:2 + len(est) - 1])
            res["pf_" + variant + "_s_per_step"] = per_step
        j = json.load(open(cal + "/summary.json"))
        res["ours_learned"] = j["rmse_xy"]
        res["ours_mrpt_default"] = j["baseline"]["rmse_xy"]
        res["learned_mrpt"] = j["mrpt"]["mmGaussian"]
        rows.append(res)
        print(f"world seed {s}: pf default {res['pf_default']:.4f}, pf learned {res['pf_learned']:.4f}, "
              f"ours learned {res['ours_learned']:.4f}", flush=True)
    better = sum(1 for r in rows if r["pf_learned"] < r["pf_default"])
    report["world"] = {"seeds": [r["seed"] for r in rows], "rows": rows, "pf_learned_better": better}
    lines = ["## Simulated laser world: the learned noise handed back to pf-localization", "",
             f"ini/laser_world.ini, seeds {a.first_seed}–{a.first_seed + a.seeds - 1}, {a.particles} particles "
             "for every filter, start box ±0.1 m, ±3° around x_1. RMSE xy [m] against the ground truth, "
             "median (quartiles):", "",
             "| filter | noise | RMSE xy |", "|---|---|---|"]
    for key, f, n in (("pf_default", "MRPT pf-localization", "recorded in the rawlog (MRPT's default)"),
                      ("pf_learned", "MRPT pf-localization", "learned by amm-calibrate (calibrated.rawlog)"),
                      ("ours_mrpt_default", "ours, MRPT's sampler", "MRPT's default"),
                      ("ours_learned", "ours", "learned")):
        m, q1, q3 = quart([r[key] for r in rows])
        lines.append(f"| {f} | {n} | {m:.4f} ({q1:.4f}–{q3:.4f}) |")
    lines += ["", f"pf-localization's RMSE with the learned noise is below its RMSE with its default noise in "
                  f"**{better} of {len(rows)}** seeds.", ""]
    return lines


def demo(a, out, report):
    data = MRPT + "/datasets"
    shipped = MRPT + "/config_files/pf-localization/localization_demo.ini"
    ours_ini = os.path.join(a.root, "ini", "laser_localization_demo.ini")
    rawlog, sm = data + "/localization_demo.rawlog", data + "/localization_demo.simplemap.gz"
    maps = mrpt_sections(shipped)
    box = (-10, 10, -15, -5, -180, 180)
    res = {"ours": [], "pf_same": [], "pf_shipped": []}
    for r in range(1, a.demo_runs + 1):
        d = os.path.join(out, "demo", f"run_{r}")
        os.makedirs(d, exist_ok=True)
        run([a.bin + "amm-localize", ours_ini, "--rawlog", rawlog, "--out", d + "/ours", "--seed", str(r)], d,
            os.path.join(d, "localize"))
        j = json.load(open(d + "/ours/summary.json"))
        res["ours"].append({"est": [(x, y, t) for _, x, y, t in tum(d + "/ours/trajectory.tum")],
                            "s_per_step": j["wall_seconds"] / j["steps"]})
        for variant, kw in (("pf_same", dict(particles=a.demo_particles)),
                            ("pf_shipped", dict(particles=40000, adaptive=True, free_cells=True))):
            rd = os.path.join(d, variant)
            os.makedirs(rd, exist_ok=True)
            pf_ini(os.path.join(rd, "pf.ini"), map_file=sm, rawlog=rawlog, logdir=rd, box=box, mrpt_maps=maps, **kw)
            est, per_step, _ = run_pf(os.path.join(rd, "pf.ini"), rd)
            res[variant].append({"est": est, "s_per_step": per_step})
        print(f"demo run {r}: ours end {res['ours'][-1]['est'][-1][:2]}, pf same-box end "
              f"{res['pf_same'][-1]['est'][-1][:2]}, pf shipped end {res['pf_shipped'][-1]['est'][-1][:2]}", flush=True)
    # amm-calibrate on the demo and pf-localization (shipped) on its calibrated.rawlog
    cd = os.path.join(out, "demo", "calibrate")
    os.makedirs(cd, exist_ok=True)
    run([a.bin + "amm-calibrate", ours_ini, "--rawlog", rawlog, "--out", cd + "/cal", "--calibrated-rawlog"], cd,
        os.path.join(cd, "calibrate"))
    rd = os.path.join(cd, "pf_learned")
    os.makedirs(rd, exist_ok=True)
    pf_ini(os.path.join(rd, "pf.ini"), map_file=sm, rawlog=cd + "/cal/calibrated.rawlog", logdir=rd, box=box,
           mrpt_maps=maps, particles=40000, adaptive=True, free_cells=True)
    cal_est, _, _ = run_pf(os.path.join(rd, "pf.ini"), rd)

    def median_distance(a_est, b_est, start=10):
        n = min(len(a_est), len(b_est))
        return statistics.median(math.hypot(a_est[k][0] - b_est[k][0], a_est[k][1] - b_est[k][1]) for k in range(start, n))

    end = (15.91, -10.01)  # where pf-localization's shipped configuration converges
    conv = lambda e: math.hypot(e[-1][0] - end[0], e[-1][1] - end[1]) < 0.5
    lines = ["## localization_demo: amm-localize and pf-localization", "",
             f"{a.demo_runs} runs each (our seeds 1–{a.demo_runs}; pf-localization unseeded). 'converged': the final "
             f"estimate within 0.5 m of ({end[0]}, {end[1]}), where pf-localization's shipped configuration ends "
             "(the corridor is ambiguous along its axis from the shipped start box).", "",
             "| filter | particles, start | converged | time per step [ms] | median distance to ours after step 10 [m], converged pairs |",
             "|---|---|---|---|---|"]
    ours = res["ours"]
    lines.append(f"| ours (amm-localize) | {a.demo_particles}, uniform over the box | "
                 f"{sum(conv(o['est']) for o in ours)}/{len(ours)} | "
                 f"{1e3 * statistics.median(o['s_per_step'] for o in ours):.1f} | – |")
    summary = {"ours_converged": sum(conv(o["est"]) for o in ours)}
    for variant, label in (("pf_same", f"{a.demo_particles}, uniform over the box (init_PDF_mode=1), no KLD"),
                           ("pf_shipped", "40000 over the box's free cells, KLD (shipped)")):
        dists = [median_distance(o["est"], p["est"]) for o, p in zip(ours, res[variant])
                 if conv(o["est"]) and conv(p["est"])]
        m, q1, q3 = quart(dists)
        n_conv = sum(conv(p["est"]) for p in res[variant])
        lines.append(f"| MRPT pf-localization | {label} | {n_conv}/{len(res[variant])} | "
                     f"{1e3 * statistics.median(p['s_per_step'] for p in res[variant]):.1f} | "
                     f"{m:.3f} ({q1:.3f}–{q3:.3f}), {len(dists)} pairs |")
        summary[variant] = {"converged": n_conv, "median_distance": m, "q25": q1, "q75": q3, "pairs": len(dists),
                            "ms_per_step": 1e3 * statistics.median(p["s_per_step"] for p in res[variant])}
    summary["ours_ms_per_step"] = 1e3 * statistics.median(o["s_per_step"] for o in ours)
    summary["pf_on_learned_noise_median_distance_to_ours_run1"] = median_distance(ours[0]["est"], cal_est)
    summary["learned_motion_ini"] = os.path.join(a.out, "demo", "calibrate", "cal", "learned_motion.ini")
    lines += ["", f"pf-localization (shipped configuration) on amm-calibrate's calibrated.rawlog: median distance to "
                  f"our run 1 after step 10: {summary['pf_on_learned_noise_median_distance_to_ours_run1']:.3f} m; the "
                  f"learned noise: `{summary['learned_motion_ini']}`.", ""]
    report["demo"] = summary
    return lines


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--root", required=True)
    p.add_argument("--build", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--parts", default="world,demo")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--particles", type=int, default=500)
    p.add_argument("--demo-runs", type=int, default=10)
    p.add_argument("--demo-particles", type=int, default=40000)
    a = p.parse_args()
    a.bin = os.path.join(a.build, "bin") + "/"
    tmp = a.out + ".partial"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    report, lines = {}, ["# Laser localisation: ours and MRPT's pf-localization", ""]
    t0 = time.monotonic()
    try:
        for part in a.parts.split(","):
            lines += {"world": world, "demo": demo}[part](a, tmp, report)
    except Failure as e:
        raise SystemExit(f"compare-laser: error: {e}")
    lines.append(f"(whole comparison: {time.monotonic() - t0:.0f} s)")
    open(os.path.join(tmp, "comparison.md"), "w").write("\n".join(lines) + "\n")
    json.dump(report, open(os.path.join(tmp, "comparison.json"), "w"), indent=2, default=str)
    shutil.rmtree(a.out, ignore_errors=True)
    os.rename(tmp, a.out)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
