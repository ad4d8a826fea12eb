#!/usr/bin/env python3
"""Check the Pinocchio benchmark binary against an independent numpy model.

Generates a random, physically valid parameter set and a few states (same ranges as
tests/src/reference.rs: lengths in [0.05, 1) m, COM offsets in ±0.3 m, masses in [0.5, 20) kg,
inertia tensors R diag(a, b, c) Rᵀ with strict triangle inequality), feeds them to the
binary, and compares its M, c, tau with a plain numpy Newton–Euler / Jacobian model of
shared/robot-model.md (no Pinocchio involved). Also checks M symmetric positive definite,
tau = M qdd + c + g(q), and c against the Lagrangian form Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q by central
differences.

Usage: check.py [BINARY] [--seed S] [--states N] [--emit-input]
Needs numpy. Not part of CI.
"""
import argparse
import subprocess
import sys

import numpy as np

HALF_PI = np.pi / 2


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


ALPHA = [0.0, -HALF_PI, 0.0, -HALF_PI, HALF_PI, HALF_PI]


class Arm:
    def __init__(self, geo, bodies):
        (self.a1, self.a2, self.a3, self.d4, self.d7, xS2, yS2, xS3, yS3, zS4, zS6,
         xcT, ycT, zcT) = geo
        self.p = [np.zeros(3), np.array([self.a1, 0, 0]), np.array([self.a2, 0, 0]),
                  np.array([self.a3, self.d4, 0]), np.zeros(3), np.zeros(3)]
        self.c = [np.zeros(3), np.array([xS2, yS2, 0]), np.array([xS3, yS3, 0]),
                  np.array([0, 0, zS4]), np.zeros(3), np.array([0, 0, zS6])]
        self.r_tool = np.array([xcT, ycT, self.d7 + zcT])  # tool COM in frame 6
        self.bodies = []
        for m, xx, yy, zz, xy, xz, yz in bodies:
            self.bodies.append((m, np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])))

    @staticmethod
    def angles(q):
        return [q[0], q[1] - HALF_PI, q[2] - q[1], q[3], q[4] + np.pi, q[5]]

    @staticmethod
    def rates(qd):
        return [qd[0], qd[1], qd[2] - qd[1], qd[3], qd[4], qd[5]]

    def outward(self, q, qd, qdd, gravity):
        rot = [rx(ALPHA[i]) @ rz(t) for i, t in enumerate(self.angles(q))]
        thd, thdd = self.rates(qd), self.rates(qdd)
        z = np.array([0.0, 0, 1])
        w = np.zeros(3); e = np.zeros(3); v = np.zeros(3); a = np.array([0, 0, gravity])
        W, E, V, A = [], [], [], []
        for i in range(6):
            rt = rot[i].T
            p = self.p[i]
            v_o = rt @ (v + np.cross(w, p))
            a_o = rt @ (a + np.cross(e, p) + np.cross(w, np.cross(w, p)))
            wp = rt @ w
            wi = wp + z * thd[i]
            ei = rt @ e + np.cross(wp, z * thd[i]) + z * thdd[i]
            ci = self.c[i]
            W.append(wi); E.append(ei)
            V.append(v_o + np.cross(wi, ci))
            A.append(a_o + np.cross(ei, ci) + np.cross(wi, np.cross(wi, ci)))
            w, e, v, a = wi, ei, v_o, a_o
        rt_ = self.r_tool
        V.append(v + np.cross(w, rt_))
        A.append(a + np.cross(e, rt_) + np.cross(w, np.cross(w, rt_)))
        W.append(w); E.append(e)
        return rot, W, E, V, A

    def mass_matrix(self, q):
        cols = []
        for j in range(6):
            ej = np.zeros(6); ej[j] = 1
            _, W, _, V, _ = self.outward(q, ej, np.zeros(6), 0.0)
            cols.append((W, V))
        M = np.zeros((6, 6))
        for r in range(6):
            for s in range(6):
                M[r, s] = sum(m * cols[r][1][b] @ cols[s][1][b] + cols[r][0][b] @ I @ cols[s][0][b]
                              for b, (m, I) in enumerate(self.bodies))
        return M

    def rnea(self, q, qd, qdd, gravity):
        rot, W, E, V, A = self.outward(q, qd, qdd, gravity)
        mT, IT = self.bodies[6]
        f = A[6] * mT
        n = IT @ E[6] + np.cross(W[6], IT @ W[6]) + np.cross(self.r_tool, f)
        tt = np.zeros(6)
        for i in reversed(range(6)):
            m, I = self.bodies[i]
            f_in = A[i] * m
            n_in = I @ E[i] + np.cross(W[i], I @ W[i])
            if i < 5:
                R = rot[i + 1]
                fc = R @ f
                nc = R @ n + np.cross(self.p[i + 1], fc)
            else:
                fc, nc = f, n
            f = f_in + fc
            n = n_in + np.cross(self.c[i], f_in) + nc
            tt[i] = n[2]
        return np.array([tt[0], tt[1] - tt[2], tt[2], tt[3], tt[4], tt[5]])


def random_tensor(rng):
    a, b = rng.uniform(0.01, 1.0, 2)
    lo = abs(a - b)
    c = lo + (a + b - lo) * rng.uniform(0.05, 0.95)
    # random rotation via QR
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    T = Q @ np.diag([a, b, c]) @ Q.T
    return [T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[0, 2], T[1, 2]]


def make_input(seed, n_states):
    rng = np.random.default_rng(seed)
    geo = list(rng.uniform(0.05, 1.0, 5)) + list(rng.uniform(-0.3, 0.3, 9))
    bodies = [[rng.uniform(0.5, 20.0)] + random_tensor(rng) for _ in range(7)]
    g0 = 9.81
    states = [(rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6), rng.uniform(-5, 5, 6))
              for _ in range(n_states)]
    toks = [repr(float(x)) for x in geo]
    for b in bodies:
        toks += [repr(float(x)) for x in b]
    toks += [repr(g0), str(n_states)]
    for q, qd, qdd in states:
        toks += [repr(float(x)) for x in np.concatenate([q, qd, qdd])]
    return geo, bodies, g0, states, " ".join(toks) + "\n"


def parse_output(text):
    out, times, cur = [], {}, None
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        if f[0] == "state":
            cur = {}; out.append(cur)
        elif f[0] in ("M", "c", "tau"):
            cur[f[0]] = np.array([float(x) for x in f[1:]])
        elif f[0] == "time":
            times[f[1]] = float(f[2])
    return out, times


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary", nargs="?", default="/work/main/target/pinocchio-bench")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--states", type=int, default=5)
    ap.add_argument("--emit-input", action="store_true")
    args = ap.parse_args()

    geo, bodies, g0, states, text = make_input(args.seed, args.states)
    if args.emit_input:
        sys.stdout.write(text)
        return 0
    res = subprocess.run([args.binary], input=text, capture_output=True, text=True, check=True)
    got, times = parse_output(res.stdout)
    assert len(got) == len(states), "state count mismatch"
    arm = Arm(geo, bodies)
    worst = {"M": 0.0, "c": 0.0, "tau": 0.0, "tau=Mqdd+c+g": 0.0, "c Lagrange": 0.0}
    ok = True
    for k, ((q, qd, qdd), g) in enumerate(zip(states, got)):
        M = g["M"].reshape(6, 6)
        if not np.allclose(M, M.T, rtol=0, atol=0):
            print(f"state {k}: M not symmetric"); ok = False
        eig = np.linalg.eigvalsh(M)
        if eig.min() <= 0:
            print(f"state {k}: M not positive definite, eigenvalues {eig}"); ok = False
        Mr = arm.mass_matrix(q)
        cr = arm.rnea(q, qd, np.zeros(6), 0.0)
        tr = arm.rnea(q, qd, qdd, g0)
        gr = arm.rnea(q, np.zeros(6), np.zeros(6), g0)
        rel = lambda a, b: np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))
        worst["M"] = max(worst["M"], rel(M, Mr))
        worst["c"] = max(worst["c"], rel(g["c"], cr))
        worst["tau"] = max(worst["tau"], rel(g["tau"], tr))
        worst["tau=Mqdd+c+g"] = max(worst["tau=Mqdd+c+g"], rel(g["tau"], M @ qdd + g["c"] + gr))
        # Lagrangian c = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, central differences (numpy model's M).
        h = 1e-5
        Mdot = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
        dT = np.array([(qd @ arm.mass_matrix(q + h * e) @ qd - qd @ arm.mass_matrix(q - h * e) @ qd)
                       / (2 * h) for e in np.eye(6)])
        worst["c Lagrange"] = max(worst["c Lagrange"], rel(g["c"], Mdot @ qd - 0.5 * dT))
        if k == 0:
            print(f"state 0: eig(M) = {np.array2string(eig, precision=4)}")
            print(f"state 0: c = {np.array2string(g['c'], precision=5)}")
            print(f"state 0: tau = {np.array2string(g['tau'], precision=5)}")
    tol = {"M": 1e-10, "c": 1e-10, "tau": 1e-10, "tau=Mqdd+c+g": 1e-10, "c Lagrange": 1e-6}
    for key, v in worst.items():
        flag = "ok" if v < tol[key] else "FAIL"
        ok &= v < tol[key]
        print(f"max rel diff {key:14s} {v:.3e}  (tol {tol[key]:.0e}) {flag}")
    for key, v in times.items():
        print(f"time {key} {v}")
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
