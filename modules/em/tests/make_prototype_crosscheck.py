"""Golden data for EffectiveVariance_test: the numpy prototype's effective-variance M-step.

Runs the prototype's own inverse / branch-weight code (functions taken verbatim from
shared/reference/em_prototype.py via ast, without running its EM) on 3 trajectories of
400 steps simulated at the thesis's constant controls (v = 3, w = 0.1, dt = 1) with
V ~ N(3, 4.5505) (thesis case 1 after the change), W ~ N(0.1, 0.5005), Γ ~ N(0, 1e-4).
The branch weights use the start parameters sV = sW = 0.5005 (all a = 0.05), sG = 1e-4.
Writes poses (x y yaw per line, trajectories separated by a blank line) and, in a header,
the prototype's sV, sW = mean of branch-weighted squared errors.

Usage: /usr/bin/python3 make_prototype_crosscheck.py PROTOTYPE.py OUT.txt"""
import ast, sys
import numpy as np

src = open(sys.argv[1]).read()
tree = ast.parse(src)
wanted = {"inverse", "inverse_b", "logdetJ", "branch_terms", "move"}
defs = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name in wanted]
assert {d.name for d in defs} == wanted
g = dict(np=np, dt=1.0, v=3.0, w=0.1, sG=1e-4, TWO=1)
exec(compile(ast.Module(body=defs, type_ignores=[]), "em_prototype.py", "exec"), g)

rng = np.random.default_rng(20130601)
M, T = 3, 400
sV_true, sW_true, sG = 9 * 0.5 + 0.01 * 0.05 + 0.05, 9 * 0.05 + 0.01 * 0.05 + 0.05, 1e-4
trajs = np.zeros((M, T + 1, 3))
for j in range(M):
    trajs[j, 0] = [200.0, 170.0, 0.0]
    for t in range(T):
        V = 3.0 + rng.normal(0, np.sqrt(sV_true))
        W = 0.1 + rng.normal(0, np.sqrt(sW_true))
        trajs[j, t + 1] = g["move"](trajs[j, t], V, W, rng.normal(0, np.sqrt(sG)))
# The C++ side reads yaw as given; wrap it like VelocityModel::propagate does.
trajs[..., 2] = np.mod(trajs[..., 2] + np.pi, 2 * np.pi) - np.pi
s0 = 9 * 0.05 + 0.01 * 0.05 + 0.05
(V, W, lf), (Vb, Wb, lb) = g["branch_terms"](trajs[:, :-1], trajs[:, 1:], s0, s0)
pf = 1 / (1 + np.exp(np.clip(lb - lf, -700, 700)))
eV = pf * (V - 3.0) ** 2 + (1 - pf) * (Vb - 3.0) ** 2
eW = pf * (W - 0.1) ** 2 + (1 - pf) * (Wb - 0.1) ** 2
with open(sys.argv[2], "w") as f:
    f.write(f"# prototype effective-variance M-step (make_prototype_crosscheck.py)\n")
    f.write(f"# sV {np.mean(eV)!r} sW {np.mean(eW)!r} backward_mass {np.mean(1 - pf)!r}\n")
    for j in range(M):
        for t in range(T + 1):
            f.write(" ".join(repr(float(x)) for x in trajs[j, t]) + "\n")
        f.write("\n")
print(np.mean(eV), np.mean(eW), np.mean(1 - pf))
