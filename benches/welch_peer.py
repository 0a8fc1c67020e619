"""The Python peer of `frfkit estimate-frf --method h1` (issue 21): pandas + scipy.signal.csd.

    python3 benches/welch_peer.py --make REC.csv [--samples 4000000]   # the benchmark record
    python3 benches/welch_peer.py REC.csv --segment 4096 [--out peer.json]

`--make` writes `t,u,y` at 1 kHz: u white Gaussian noise (numpy's default_rng(2)), y = G u + 1 %
output noise with G the discrete second-order low-pass of scipy.signal.butter(2, 0.1) — a
random-excitation record as the thesis' §3.3 uses, floats in shortest round-trip form.

The estimate is what a control engineer would write: pandas.read_csv of the two columns,
scipy.signal.csd(u, y) / scipy.signal.welch(u) — H1 = S_yu/S_uu (eq. 3.22) — with a Hann
window of --segment samples, 50 % overlap, no detrending (frfkit's defaults). Prints
`compute_s=` (after imports); writes the frequencies and H1 with --out.
"""

import argparse
import json
import time

import numpy as np
import pandas as pd
from scipy import signal


def make(path, n):
    rng = np.random.default_rng(2)
    u = rng.standard_normal(n)
    b, a = signal.butter(2, 0.1)
    y = signal.lfilter(b, a, u)
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    t = np.arange(n) / 1000.0
    with open(path, "w") as fh:
        fh.write("t,u,y\n")
        # repr: the shortest round-trip form (what frfkit writes)
        fh.writelines(f"{ti!r},{ui!r},{yi!r}\n" for ti, ui, yi in zip(t.tolist(), u.tolist(), y.tolist()))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("record", nargs="?")
    ap.add_argument("--make")
    ap.add_argument("--samples", type=int, default=4_000_000)
    ap.add_argument("--segment", type=int, default=4096)
    ap.add_argument("--out")
    a = ap.parse_args()
    if a.make:
        make(a.make, a.samples)
        return
    t0 = time.perf_counter()
    d = pd.read_csv(a.record, usecols=["t", "u", "y"])
    fs = 1.0 / (d["t"].iloc[1] - d["t"].iloc[0])
    u, y = d["u"].to_numpy(), d["y"].to_numpy()
    kw = dict(fs=fs, window="hann", nperseg=a.segment, noverlap=a.segment // 2, detrend=False)
    f, syu = signal.csd(u, y, **kw)
    _, suu = signal.welch(u, **kw)
    h = syu / suu
    compute = time.perf_counter() - t0
    print(f"compute_s={compute:.6f} lines={f.size}")
    if a.out:
        json.dump({"freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}, open(a.out, "w"))


if __name__ == "__main__":
    main()
