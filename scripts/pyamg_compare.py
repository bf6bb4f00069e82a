#!/usr/bin/env python3
"""Solve the Matrix Market systems written by `isph matrices` with pyamg's
smoothed_aggregation_solver (a development-time reference, not a dependency of isph).

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install pyamg scipy
    isph matrices cases/poiseuille.toml --set resolution.n=448 --out out/matrices
    /tmp/venv/bin/python scripts/pyamg_compare.py out/matrices [--tolerance 1e-10]

Same right side as isph (b = A x_true, x_i = sin(i) + cos(0.37 i)), zero initial guess, CG
acceleration for symmetric matrices (BiCGSTAB otherwise), relative residual `tolerance`.
Prints pyamg's defaults, pyamg with isph's smoother (Chebyshev degree 2), with isph's strength
threshold (0.03) and with both, beside isph's solves.json, and writes pyamg.json.
"""
import json
import sys
import time

import numpy as np
import pyamg
import scipy.io
import scipy.sparse


def solve(a, b, x_true, tol, **kwargs):
    t0 = time.perf_counter()
    ml = pyamg.smoothed_aggregation_solver(a, **kwargs)
    setup = time.perf_counter() - t0
    symmetric = abs(a - a.T).max() <= 1e-12 * abs(a).max()
    residuals = []
    t0 = time.perf_counter()
    x = ml.solve(b, x0=np.zeros_like(b), tol=tol, maxiter=20000,
                 accel="cg" if symmetric else "bicgstab", residuals=residuals)
    solve_s = time.perf_counter() - t0
    rel = np.linalg.norm(b - a @ x) / np.linalg.norm(b)
    return {
        "iterations": len(residuals) - 1,
        "residual": float(rel),
        "error": float(abs(x - x_true).max() / abs(x_true).max()),
        "setup_s": setup,
        "solve_s": solve_s,
        "levels": len(ml.levels),
        "operator_complexity": float(ml.operator_complexity()),
    }


def main():
    folder = sys.argv[1]
    tol = float(sys.argv[sys.argv.index("--tolerance") + 1]) if "--tolerance" in sys.argv else 1e-10
    isph = json.load(open(f"{folder}/solves.json"))
    report = {}
    chebyshev = ("chebyshev", {"degree": 2})
    variants = {
        "pyamg default": {},
        "pyamg chebyshev": {"presmoother": chebyshev, "postsmoother": chebyshev},
        "pyamg theta 0.03": {"strength": ("symmetric", {"theta": 0.03})},
        "pyamg theta 0.03 chebyshev": {"strength": ("symmetric", {"theta": 0.03}),
                                        "presmoother": chebyshev, "postsmoother": chebyshev},
    }
    for name in isph:
        a = scipy.sparse.csr_matrix(scipy.io.mmread(f"{folder}/{name}.mtx"))
        i = np.arange(a.shape[0], dtype=float)
        x_true = np.sin(i) + np.cos(0.37 * i)
        b = a @ x_true
        report[name] = {}
        for label, kwargs in variants.items():
            r = solve(a, b, x_true, tol, **kwargs)
            report[name][label] = r
            print(f"{name} n={a.shape[0]} {label}: {r['iterations']} its, setup {r['setup_s']:.3f} s, "
                  f"solve {r['solve_s']:.3f} s, levels {r['levels']}, complexity {r['operator_complexity']:.2f}")
        for t in isph[name]:
            print(f"{name} n={a.shape[0]} isph {t['preconditioner']}: {t['iterations']} its, "
                  f"setup {t['setup_s']:.3f} s, solve {t['solve_s']:.3f} s, levels {t['levels']}, "
                  f"complexity {t['operator_complexity']:.2f}")
    json.dump(report, open(f"{folder}/pyamg.json", "w"), indent=2)


if __name__ == "__main__":
    main()
