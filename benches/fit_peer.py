"""The Python peer of `frfkit fit` (issue 21): vector fitting + scipy.optimize.least_squares.

    python3 benches/fit_peer.py --make FRF.json           # the benchmark FRF (seeded)
    python3 benches/fit_peer.py FRF.json --order 8 [--out peer.json]

`--make` writes the order-8 case of the benchmarks as frfkit/frf@1: four lightly damped modes
(0.5, 7, 60, 300 Hz; ζ = 0.05, 0.02, 0.1, 0.03; gains 1…4), 2000 log-spaced lines 0.1–500 Hz,
circular complex noise of 1 % of |H| (numpy's default_rng(1)) and that std attached.

The fit is what a control engineer would write with numpy and scipy, done the way frfkit does
it so that both reach the same optimum: the SISO FRF weighted by 1/std in the scaled variable
s/ω₀ (ω₀ = 2π·f_max); vector fitting (Gustavsen & Semlyen 1999) from complex pairs with 1 %
damping log-spaced over the band, unstable poles reflected, until max|σ − 1| < 1e-10 (at
most 50 iterations); then the variable-projection cost (residues by numpy.linalg.lstsq for
given poles) minimised over (ln ω_n, logit ζ) by scipy.optimize.least_squares (MINPACK's
Levenberg–Marquardt, its finite-difference Jacobian). Prints `compute_s=` (after imports)
and `cost=` (V = Σ|w(H − Ĥ)|²); writes the poles and V with --out.
"""

import argparse
import json
import time

import numpy as np
from scipy.optimize import least_squares


def make(path):
    modes = [(0.5, 0.05), (7.0, 0.02), (60.0, 0.1), (300.0, 0.03)]
    f = 0.1 * 5000.0 ** (np.arange(2000) / 1999.0)
    s = 2j * np.pi * f
    h = sum((k + 1) * (2 * np.pi * fm) ** 2 / (s * s + 2 * z * 2 * np.pi * fm * s + (2 * np.pi * fm) ** 2)
            for k, (fm, z) in enumerate(modes))
    rng = np.random.default_rng(1)
    sd = 0.01 * np.abs(h)
    h = h + (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) * sd / np.sqrt(2)
    doc = {"schema": "frfkit/frf@1", "inputs": ["u"], "outputs": ["y"], "freq_hz": f.tolist(),
           "re": [[h.real.tolist()]], "im": [[h.imag.tolist()]], "std": [[sd.tolist()]]}
    with open(path, "w") as fh:
        # repr of a Python float is the shortest round-trip form, as frfkit writes
        json.dump(doc, fh)


def basis(p, real, pairs):
    """Columns 1/(p − q) per real pole, (a + b, j(a − b)) per pair (frfkit's basis)."""
    cols = [1.0 / (p - q) for q in real]
    for q in pairs:
        a, b = 1.0 / (p - q), 1.0 / (p - np.conj(q))
        cols += [a + b, 1j * (a - b)]
    return np.stack(cols, axis=1)


def stack(m):
    return np.concatenate([m.real, m.imag], axis=0)


def split(eigs):
    real = sorted(e.real for e in eigs if abs(e.imag) <= 1e-12 * abs(e))
    pairs = sorted((e for e in eigs if e.imag > 1e-12 * abs(e)), key=abs)
    return real, pairs


def vector_fit(p, h, w, real, pairs, iters=50):
    n = len(real) + 2 * len(pairs)
    for it in range(1, iters + 1):
        phi = basis(p, real, pairs)
        a = np.concatenate([w[:, None] * phi, -(w * h)[:, None] * phi], axis=1)
        sol = np.linalg.lstsq(stack(a), stack(w * h), rcond=None)[0]
        ct = sol[n:]
        # σ = 1 + c̃ᵀ(pI − A)⁻¹b: zeros are eig(A − b c̃ᵀ)
        am = np.zeros((n, n))
        bm = np.zeros(n)
        k = 0
        for q in real:
            am[k, k], bm[k] = q, 1.0
            k += 1
        for q in pairs:
            am[k:k + 2, k:k + 2] = [[q.real, q.imag], [-q.imag, q.real]]
            bm[k] = 2.0
            k += 2
        dev = np.max(np.abs(phi @ ct))
        eigs = np.linalg.eigvals(am - np.outer(bm, ct))
        eigs = np.where(eigs.real > 0, -eigs.real + 1j * eigs.imag, eigs)
        real, pairs = split(eigs)
        if dev < 1e-10:
            break
    return real, pairs, it


EPS = 1e-12


def to_theta(real, pairs):
    t = [np.log(-q) for q in real]
    for q in pairs:
        wn = abs(q)
        z = (-q.real / wn - EPS) / (1 - EPS)
        t += [np.log(wn), np.log(z / (1 - z))]
    return np.array(t)


def from_theta(t, nr):
    real = [-np.exp(x) for x in t[:nr]]
    pairs = []
    for k in range(nr, len(t), 2):
        wn = np.exp(t[k])
        z = EPS + (1 - EPS) / (1 + np.exp(-t[k + 1]))
        pairs.append(wn * (-z + 1j * np.sqrt(max(1 - z * z, 0.0))))
    return real, pairs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("frf", nargs="?")
    ap.add_argument("--make")
    ap.add_argument("--order", type=int, default=8)
    ap.add_argument("--out")
    a = ap.parse_args()
    if a.make:
        make(a.make)
        return
    t0 = time.perf_counter()
    d = json.load(open(a.frf))
    f = np.array(d["freq_hz"])
    h = np.array(d["re"][0][0]) + 1j * np.array(d["im"][0][0])
    w = 1.0 / np.array(d["std"][0][0])
    w0 = 2 * np.pi * f[-1]
    p = 1j * 2 * np.pi * f / w0
    npair = a.order // 2
    lo, hi = 2 * np.pi * f[0], 2 * np.pi * f[-1]
    wk = lo * (hi / lo) ** (np.arange(npair) / max(npair - 1, 1))
    pairs = list((-wk / 100 + 1j * wk) / w0)
    real = [-np.sqrt(lo * hi) / w0] if a.order % 2 else []
    real, pairs, sk_iters = vector_fit(p, h, w, real, pairs)
    b = stack(w * h)

    def residual(theta):
        re, pa = from_theta(theta, len(real))
        m = stack(w[:, None] * basis(p, re, pa))
        y = np.linalg.lstsq(m, b, rcond=None)[0]
        return b - m @ y

    theta0 = to_theta(real, pairs)
    cost_sk = float(np.sum(residual(theta0) ** 2))
    sol = least_squares(residual, theta0, method="lm", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    cost = float(np.sum(sol.fun ** 2))
    compute = time.perf_counter() - t0
    re, pa = from_theta(sol.x, len(real))
    print(f"compute_s={compute:.6f} cost={cost!r} cost_sk={cost_sk!r} sk_iterations={sk_iters} "
          f"nfev={sol.nfev}")
    if a.out:
        poles = [complex(q) * w0 for q in list(re) + list(pa)]
        json.dump({"cost": cost, "poles_re": [q.real for q in poles], "poles_im": [q.imag for q in poles]},
                  open(a.out, "w"))


if __name__ == "__main__":
    main()
