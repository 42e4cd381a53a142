#!/usr/bin/env python3
"""Reference values for penfit's random-effects fit (src/fit/random_effects.rs).

An independent implementation in plain Python (no numpy): the linear
random-effects meta-regression y_i = b0 + b1 x_i + u_i + e_i, with
u_i ~ N(0, tau^2) and e_i ~ N(0, v_i), v_i known. tau^2 is estimated by REML
and by ML with Fisher scoring on tau^2 (Viechtbauer 2005, J. Educ. Behav.
Stat. 30:261-293, eqs. 7-8 and 13-14), and checked against a golden-section
search on the profile likelihood. The output, random_effects_reml.json, is
checked in beside this script and read by tests/fit_model_error.rs.

Run: python3 tests/reference/random_effects_reml.py > tests/reference/random_effects_reml.json
"""
import json
import math

# Twelve observations (x, y, known variance v): a fixed table, so the
# reference does not depend on any random generator.
DATA = [
    (0.10, 1.210, 0.0040), (0.25, 1.050, 0.0070), (0.40, 1.180, 0.0030),
    (0.55, 0.870, 0.0100), (0.70, 0.990, 0.0050), (0.85, 0.760, 0.0080),
    (1.00, 0.905, 0.0020), (1.15, 0.620, 0.0060), (1.30, 0.780, 0.0120),
    (1.45, 0.540, 0.0040), (1.60, 0.705, 0.0090), (1.75, 0.430, 0.0030),
]


def solve(a, b):
    """Gaussian elimination with partial pivoting."""
    n = len(a)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                for k in range(c, n + 1):
                    m[r][k] -= f * m[c][k]
    return [m[i][n] / m[i][i] for i in range(n)]


def inverse(a):
    n = len(a)
    cols = [solve(a, [1.0 if i == j else 0.0 for i in range(n)]) for j in range(n)]
    return [[cols[j][i] for j in range(n)] for i in range(n)]


def det(a):
    n = len(a)
    m = [row[:] for row in a]
    d = 1.0
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        if p != c:
            m[c], m[p] = m[p], m[c]
            d = -d
        d *= m[c][c]
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            for k in range(c, n):
                m[r][k] -= f * m[c][k]
    return d


X = [[1.0, x] for x, _, _ in DATA]
Y = [y for _, y, _ in DATA]
V = [v for _, _, v in DATA]
N, P = len(DATA), 2


def gls(tau2):
    w = [1.0 / (v + tau2) for v in V]
    xtwx = [[sum(w[i] * X[i][a] * X[i][b] for i in range(N)) for b in range(P)] for a in range(P)]
    xtwy = [sum(w[i] * X[i][a] * Y[i] for i in range(N)) for a in range(P)]
    beta = solve(xtwx, xtwy)
    r = [Y[i] - sum(X[i][a] * beta[a] for a in range(P)) for i in range(N)]
    return w, xtwx, beta, r


def minus2ll(tau2, reml):
    w, xtwx, _, r = gls(tau2)
    val = sum(-math.log(wi) for wi in w) + sum(wi * ri * ri for wi, ri in zip(w, r))
    if reml:
        val += math.log(det(xtwx))
    return val


def p_matrix(tau2):
    w, xtwx, _, _ = gls(tau2)
    inv = inverse(xtwx)
    return [[(w[i] if i == j else 0.0) - w[i] * w[j] * sum(X[i][a] * inv[a][b] * X[j][b]
             for a in range(P) for b in range(P)) for j in range(N)] for i in range(N)]


def fisher_scoring(reml):
    tau2 = 0.01
    for _ in range(200):
        w, _, _, r = gls(tau2)
        if reml:
            pm = p_matrix(tau2)
            py = [sum(pm[i][j] * Y[j] for j in range(N)) for i in range(N)]
            score = -0.5 * sum(pm[i][i] for i in range(N)) + 0.5 * sum(x * x for x in py)
            info = 0.5 * sum(pm[i][j] * pm[j][i] for i in range(N) for j in range(N))
        else:
            score = -0.5 * sum(w) + 0.5 * sum((wi * ri) ** 2 for wi, ri in zip(w, r))
            info = 0.5 * sum(wi * wi for wi in w)
        new = max(0.0, tau2 + score / info)
        if abs(new - tau2) < 1e-15:
            break
        tau2 = new
    return tau2


def golden(reml, lo=0.0, hi=1.0):
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    for _ in range(200):
        if minus2ll(c, reml) < minus2ll(d, reml):
            b = d
        else:
            a = c
        c, d = b - g * (b - a), a + g * (b - a)
    return 0.5 * (a + b)


out = {"data": [{"x": x, "y": y, "v": v} for x, y, v in DATA]}
for name, reml in (("reml", True), ("ml", False)):
    t_fs = fisher_scoring(reml)
    t_gs = golden(reml)
    assert abs(t_fs - t_gs) < 1e-9, (name, t_fs, t_gs)
    _, xtwx, beta, _ = gls(t_fs)
    cov = inverse(xtwx)
    const = (N - P if reml else N) * math.log(2.0 * math.pi)
    out[name] = {
        "tau2": t_fs,
        "beta": beta,
        "se": [math.sqrt(cov[0][0]), math.sqrt(cov[1][1])],
        "log_likelihood": -0.5 * (minus2ll(t_fs, reml) + const),
    }
print(json.dumps(out, indent=2))
