#!/usr/bin/env python3
"""Lattice sums of the 2D cubic spline (METHOD.md §3) on the unit square lattice, written apart
from the Rust code as an oracle for its tests: the kernel sum S0(k) = sum_j W(r_j) and the
moment M(k) = -sum_j F(r_j) x_j^2 (h = k, dx = 1, V = 1), and the roots of M(k) = 1.

    python3 scripts/lattice_sums.py
"""
import math


def spline(k, r):
    """(W, F = W'/r) of the cubic spline with h = k at distance r > 0."""
    q = r / k
    w0 = 15.0 / (7.0 * math.pi * k * k)
    if q < 1.0:
        return w0 * (2.0 / 3.0 - q * q + 0.5 * q ** 3), w0 / k * (-2.0 * q + 1.5 * q * q) / r
    if q < 2.0:
        return w0 * (2.0 - q) ** 3 / 6.0, w0 / k * (-0.5 * (2.0 - q) ** 2) / r
    return 0.0, 0.0


def sums(k):
    reach = int(2 * k) + 1
    s0 = 15.0 / (7.0 * math.pi * k * k) * 2.0 / 3.0  # W(0)
    m = 0.0
    for a in range(-reach, reach + 1):
        for b in range(-reach, reach + 1):
            if a == 0 and b == 0:
                continue
            w, f = spline(k, math.hypot(a, b))
            s0 += w
            m -= f * a * a
    return s0, m


def offset_sum(k, dx, dy):
    """sum_j W(|z - x_j|) for z offset by (dx, dy) spacings from a lattice node."""
    reach = int(2 * k) + 2
    return sum(spline(k, math.hypot(a + dx, b + dy))[0]
               for a in range(-reach, reach + 1) for b in range(-reach, reach + 1))


def roots(lo=1.0, hi=3.0, step=5e-4):
    out, k, prev = [], lo, sums(lo)[1] - 1.0
    while k < hi:
        k2 = k + step
        cur = sums(k2)[1] - 1.0
        if (prev < 0) != (cur < 0):
            a, b = k, k2
            for _ in range(60):
                c = 0.5 * (a + b)
                if (sums(a)[1] - 1.0 < 0) != (sums(c)[1] - 1.0 < 0):
                    b = c
                else:
                    a = c
            out.append(0.5 * (a + b))
        k, prev = k2, cur
    return out


if __name__ == "__main__":
    for k in [1.2, 1.5, 1.52, 1.6, 2.0, 3.0]:
        s0, m = sums(k)
        print(f"k = {k}: kernel sum {s0!r}, moment {m!r}")
    print("kernel sum half a spacing off the nodes, k = 1.52:", repr(offset_sum(1.52, 0.5, 0.5)))
    print("roots of M(k) = 1 on [1, 3]:", [round(r, 10) for r in roots()])
