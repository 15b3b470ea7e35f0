#!/usr/bin/env python3
"""scipy SLSQP on the BAS formulation of terra_mech (reference timing).

Same problem as `terra_mech::bas_bounds` with `BoundsConfig::default()`
and the criterion bench `bounds/bas_both_bounds_all_starts`:

* forward model: eqs. 4-2 to 4-9, graded 24-node Gauss-Legendre panels
  split at theta_m (crates/terra_mech/src/quadrature.rs), numpy-vectorized;
* variables scaled to [0, 1]: k, n, c1, c2, c, tan(phi) (linear), K, and
  f = -theta2/theta1; theta1 from the absolute sinkage (eq. 4-19);
* equality constraints: scaled load and torque residuals;
* 12 seeded random starts, each projected onto the constraints (nearest
  point, SLSQP), then min and max of DP/W from the projection; scipy's
  default finite-difference gradients, ftol 1e-8.

It does not reproduce our extra (k, c)-elimination starts, so it runs
fewer SLSQP problems than the Rust code (24 bound runs + 12 projections).

Usage: python3 bas_scipy.py [repeats]
"""

import sys
import time

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.optimize import minimize

R, B = 0.10, 0.051  # TORTOISE wheel
LO = np.array([1.0e6, 0.578, 0.18, 0.32, 0.0, np.tan(np.radians(15.0)), 0.01])
HI = np.array([3.0e6, 1.2, 0.43, 0.41, 42.0e3, np.tan(np.radians(43.0)), 0.04])

x, w = leggauss(24)
u = 0.5 * (x + 1.0)
S_NODES = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
W_NODES = 0.5 * w * 30.0 * u * u * (1.0 - u) ** 2


def forces(p, slip, theta1, theta2):
    k, n, c1, c2, c, tphi, kk = p
    ratio = np.clip(c1 + c2 * slip, 0.0, 1.0)
    tm = np.clip(ratio * theta1, theta2, theta1)
    cos1, sin1 = np.cos(theta1), np.sin(theta1)
    # rear and front panels in their unit coordinates
    th = np.concatenate([theta2 + (tm - theta2) * S_NODES, tm + (theta1 - tm) * S_NODES])
    arg = np.concatenate([theta1 - (theta1 - tm) * S_NODES, tm + (theta1 - tm) * S_NODES])
    wt = np.concatenate([(tm - theta2) * W_NODES, (theta1 - tm) * W_NODES])
    defl = np.maximum(R * (np.cos(arg) - cos1), 0.0)
    s = np.where(defl > 0.0, defl ** n, 0.0)
    j = R * (theta1 - th - (1.0 - slip) * (sin1 - np.sin(th)))
    e = np.sign(j) * -np.expm1(-np.abs(j) / kk)
    sigma = k * s
    tau = (c + sigma * tphi) * e
    ct, st = np.cos(th), np.sin(th)
    load = R * B * np.sum(wt * (sigma * ct + tau * st))
    dp = R * B * np.sum(wt * (tau * ct - sigma * st))
    torque = R * R * B * np.sum(wt * tau)
    return load, dp, torque


def bas(torque_nm, load_n, sinkage_m, slip, starts=12, seed=0x7E44A):
    theta1 = np.arccos(1.0 - sinkage_m / R)

    def unpack(v):
        v = np.clip(v, 0.0, 1.0)
        return LO + v[:7] * (HI - LO), -v[7] * theta1

    def evaluate(v):
        p, t2 = unpack(v)
        w_, dp, t = forces(p, slip, theta1, t2)
        return dp / load_n, np.array([(w_ - load_n) / load_n, (t - torque_nm) / (R * load_n)])

    cons = {"type": "eq", "fun": lambda v: evaluate(v)[1]}
    bounds = [(0.0, 1.0)] * 8
    opts = {"ftol": 1e-8, "maxiter": 200}
    rng = np.random.default_rng(seed)
    lo, hi = np.inf, -np.inf
    for _ in range(starts):
        v0 = rng.random(8)
        proj = minimize(lambda v: np.sum((v - v0) ** 2), v0, method="SLSQP",
                        bounds=bounds, constraints=[cons], options=opts)
        if np.max(np.abs(evaluate(proj.x)[1])) > 1e-7:
            continue
        for sign in (1.0, -1.0):
            r = minimize(lambda v: sign * evaluate(v)[0], proj.x, method="SLSQP",
                         bounds=bounds, constraints=[cons], options=opts)
            dpw, res = evaluate(r.x)
            if np.max(np.abs(res)) <= 1e-7:
                lo, hi = min(lo, dpw), max(hi, dpw)
    return lo, hi


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    # The bench measurement: the Table 4-2 centre soil with c = 3 kPa,
    # 35 N, slip 0.5 (torque and sinkage from terra_mech's forward model).
    torque_nm, sinkage_m = 1.461567650494365, 0.006208693055009007
    if len(sys.argv) > 3:
        torque_nm, sinkage_m = float(sys.argv[2]), float(sys.argv[3])
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        lo, hi = bas(torque_nm, 35.0, sinkage_m, 0.5)
        times.append(time.perf_counter() - t0)
    print(f"scipy {__import__('scipy').__version__} SLSQP, BAS both bounds, 12 starts: "
          f"lower {lo:.4f} upper {hi:.4f}; {1e3 * min(times):.0f} ms best of {repeats} "
          f"(median {1e3 * float(np.median(times)):.0f} ms)")


if __name__ == "__main__":
    main()
