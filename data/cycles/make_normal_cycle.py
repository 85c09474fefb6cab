"""Write normal_cycle.mot: one normal gait cycle, right heel strike to right heel strike,
0-100 % in 2 % steps, from the phase-by-phase sagittal key values of Perry & Burnfield
(Gait Analysis: Normal and Pathological Function, 2nd ed., SLACK 2010) joined by a
periodic cubic spline. The left leg is the right half a cycle later (a symmetric walk).

    python3 data/cycles/make_normal_cycle.py > data/cycles/normal_cycle.mot
"""

# Phase ends (% of the cycle): initial contact, loading response, mid stance, terminal
# stance, pre-swing (toe-off at 62 %), initial swing, mid swing, terminal swing.
PERCENT = [0, 12, 31, 50, 62, 75, 87, 100]
# Thigh from the vertical, flexion positive (Perry measures hip motion of the thigh
# against the vertical; the "apparent hyperextension" of terminal stance is 20 deg).
HIP_DEG = [20, 20, 0, -20, -10, 15, 25, 20]
# Knee flexion.
KNEE_DEG = [5, 15, 5, 5, 40, 60, 25, 5]


def periodic_spline(xs, ys, period):
    """The periodic cubic spline through (xs, ys), ys[-1] == ys[0], as a function."""
    n = len(xs) - 1
    h = [xs[i + 1] - xs[i] for i in range(n)]
    # Second derivatives m_0..m_{n-1} (m_n = m_0): a cyclic linear system.
    a = [[0.0] * n for _ in range(n)]
    b = [0.0] * n
    for i in range(n):
        hp, hn = h[i - 1], h[i]
        a[i][(i - 1) % n] += hp / 6
        a[i][i] += (hp + hn) / 3
        a[i][(i + 1) % n] += hn / 6
        b[i] = (ys[i + 1] - ys[i]) / hn - (ys[i] - ys[i - 1]) / hp
    for c in range(n):  # Gaussian elimination with partial pivoting
        p = max(range(c, n), key=lambda r: abs(a[r][c]))
        a[c], a[p], b[c], b[p] = a[p], a[c], b[p], b[c]
        for r in range(c + 1, n):
            f = a[r][c] / a[c][c]
            a[r] = [x - f * y for x, y in zip(a[r], a[c])]
            b[r] -= f * b[c]
    m = [0.0] * n
    for r in reversed(range(n)):
        m[r] = (b[r] - sum(a[r][k] * m[k] for k in range(r + 1, n))) / a[r][r]
    m.append(m[0])

    def f(x):
        x %= period
        i = max(k for k in range(n) if xs[k] <= x)
        t0, t1 = xs[i + 1] - x, x - xs[i]
        return (m[i] * t0**3 + m[i + 1] * t1**3) / (6 * h[i]) + (
            ys[i] / h[i] - m[i] * h[i] / 6
        ) * t0 + (ys[i + 1] / h[i] - m[i + 1] * h[i] / 6) * t1

    return f


hip = periodic_spline(PERCENT, HIP_DEG, 100.0)
knee = periodic_spline(PERCENT, KNEE_DEG, 100.0)
rows = [2 * i for i in range(51)]
print("normal_cycle")
print("version=1")
print(f"nRows={len(rows)}")
print("nColumns=6")
print("inDegrees=yes")
print("time is % of the gait cycle from right heel strike; Perry & Burnfield 2010 key values")
print("endheader")
print("time\tpelvis_tilt\thip_flexion_r\tknee_angle_r\thip_flexion_l\tknee_angle_l")
for p in rows:
    q = p + 50  # the left leg, half a cycle later
    # OpenSim's gait2392 knee_angle is negative in flexion.
    print(f"{p:.1f}\t0.000\t{hip(p):.3f}\t{-knee(p):.3f}\t{hip(q):.3f}\t{-knee(q):.3f}")
