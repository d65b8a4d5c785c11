#!/usr/bin/env python3
"""The `lagrange` goal function f(q) = y_final, written as a researcher would
write it with SciPy: one `solve_ivp` (DOP853, a terminal event, the same
tolerances as airgem) per shot. The peer of airgem's benchmark.

    scipy_shot.py check AIRGEM_BINARY     # agree with `airgem shot --json` to 1e-8 on 5 task vectors
    scipy_shot.py bench SAMPLE.csv N      # time N shots of a sample written by examples/bench.rs

The model (README, "The two models"): two uniform thin rods of mass m and
length L, absolute angles th1, th2 clockwise from +y, d = th1 - th2,
M(d) [th1'', th2''] + C = Q with M = m L^2 [[4/3, cos d/2], [cos d/2, 1/3]],
C = m L^2/2 [sin d w2^2, -sin d w1^2], Q = (-M_O + M_A, -M_A),
M_O = kO (th1 - thO0) + cO w1, M_A = kA (th2 - th1 - thA0) + cA (w2 - w1).
The strike is the first outward crossing |r_B| = r_P = y_p0; after it the
mallet velocity is rotated by -beta, V0 = (1 + e) v_n and the puck stops at
y_p0 + V0 |V0| / (2 mu g).
"""

import json
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

L, M = 1.0, 1.0
E_REST, MU, G = 0.8, 0.2, 9.81
Y0 = [np.pi / 2, 0.0, -np.pi / 2, 0.0]
HORIZON = 100.0
RTOL = ATOL = 1e-10


def rhs(t, y, k_o, c_o, k_a, c_a, th_o0, th_a0):
    th1, w1, th2, w2 = y
    d = th1 - th2
    s, c = np.sin(d), np.cos(d)
    m_o = k_o * (th1 - th_o0) + c_o * w1
    m_a = k_a * (th2 - th1 - th_a0) + c_a * (w2 - w1)
    ml2 = M * L * L
    # Q - C, and the 2x2 mass matrix (over m L^2) inverted in closed form.
    r1 = -m_o + m_a - ml2 / 2 * s * w2 * w2
    r2 = -m_a + ml2 / 2 * s * w1 * w1
    det = ml2 * (4 / 9 - c * c / 4)
    a1 = (r1 / 3 - c / 2 * r2) / det
    a2 = (4 / 3 * r2 - c / 2 * r1) / det
    return [w1, a1, w2, a2]


def shot(q):
    """y_final (m) for task vector q = (kO, cO, kA, cA, thO0, thA0, yP0)."""
    k_o, c_o, k_a, c_a, th_o0, th_a0, y_p0 = q

    def strike(t, y, *args):
        return 2 * L * L * (1 + np.cos(y[0] - y[2])) - y_p0 * y_p0

    strike.terminal = True
    strike.direction = 1
    sol = solve_ivp(rhs, (0.0, HORIZON), Y0, method="DOP853", rtol=RTOL, atol=ATOL,
                    events=strike, args=(k_o, c_o, k_a, c_a, th_o0, th_a0))
    if sol.status != 1:
        return float("nan")
    th1, w1, th2, w2 = sol.y_events[0][0]
    beta = np.arctan2(L * (np.sin(th1) + np.sin(th2)), L * (np.cos(th1) + np.cos(th2)))
    th1, th2 = th1 - beta, th2 - beta
    v_n = -(np.sin(th1) * w1 + np.sin(th2) * w2) * L
    v0 = (1 + E_REST) * v_n
    return y_p0 + v0 * abs(v0) / (2 * MU * G)


CHECK_QS = [
    (10.0, 5.0, 10.0, 5.0, 0.7227, -1.4454, 0.4466),
    (10.0, 5.0, 11.367039, 5.0, 0.7227, -1.4454, 0.4466),
    (12.0, 4.0, 9.0, 6.0, 0.6, -1.3, 0.5),
    (8.0, 6.0, 14.0, 3.0, 0.9, -1.6, 0.35),
    (10.5, 5.5, 11.0, 4.5, 0.75, -1.5, 0.8),
]


def check(airgem):
    worst = 0.0
    for q in CHECK_QS:
        out = subprocess.run([airgem, "shot", "--json", "--q", ",".join(repr(v) for v in q)],
                             check=True, capture_output=True, text=True).stdout
        ours = json.loads(out)["y_final"]
        peer = shot(q)
        diff = abs(ours - peer)
        worst = max(worst, diff)
        print(f"q = {q}: airgem {ours:.12f}  scipy {peer:.12f}  |diff| {diff:.2e} m")
    ok = worst <= 1e-8
    print(f"max |diff| {worst:.2e} m: {'ok' if ok else 'FAILED'} (tolerance 1e-8 m)")
    return 0 if ok else 1


def bench(path, n):
    rows = np.loadtxt(path, delimiter=",", skiprows=1)[:n]
    t0 = time.perf_counter()
    ys = [shot(r[:7]) for r in rows]
    dt = time.perf_counter() - t0
    diff = np.nanmax(np.abs(np.array(ys) - rows[:, 7]))
    print(f"scipy_shots {len(rows)}")
    print(f"scipy_seconds {dt:.3f}")
    print(f"scipy_rate {len(rows) / dt:.1f}")
    print(f"scipy_max_diff {diff:.3e}")
    return 0


def main(argv):
    if len(argv) == 3 and argv[1] == "check":
        return check(argv[2])
    if len(argv) == 4 and argv[1] == "bench":
        return bench(argv[2], int(argv[3]))
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
