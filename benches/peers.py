"""The peer of `frfkit estimate-frf` (periodic, indirect / closed loop) in pandas + numpy.

    python3 benches/peers.py SIGNAL.json EXP1.csv[.gz] [EXP2 ...] --inputs up,us \
        --outputs pp,ps [--transient-periods 1] [--check FRFKIT-OUT.json] [--out G.json]

Per experiment file (one per excitation direction): pandas.read_csv (gzip by the extension),
drop the transient periods, rfft every kept period, keep the excited lines, average over
periods. Then per line G = Y·U⁻¹ with Y[:, j], U[:, j] the averaged output and input spectra of
experiment j (the indirect estimate: the references cancel, (Y/R)(U/R)⁻¹ = Y·U⁻¹). Prints one
line: `compute_s=… cpu_s=… max_rel_diff=…` — time and CPU after Python's imports, and with
--check the largest |G_frfkit − G_numpy| / |G_numpy| over every element and line.
"""

import argparse
import json
import resource
import sys
import time

import numpy as np
import pandas as pd


def cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("signal")
    ap.add_argument("experiments", nargs="+")
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--outputs", required=True)
    ap.add_argument("--transient-periods", type=int, default=1)
    ap.add_argument("--check")
    ap.add_argument("--out")
    a = ap.parse_args()
    t0, c0 = time.perf_counter(), cpu_seconds()
    sig = json.load(open(a.signal))
    n = sig["samples_per_period"]
    k = np.array(sig["lines"]["k"])
    ins, outs = a.inputs.split(","), a.outputs.split(",")
    nu, ny, nf = len(ins), len(outs), len(k)
    U = np.zeros((nf, nu, len(a.experiments)), complex)
    Y = np.zeros((nf, ny, len(a.experiments)), complex)
    for j, path in enumerate(a.experiments):
        df = pd.read_csv(path, usecols=ins + outs)
        for target, cols in ((U, ins), (Y, outs)):
            for i, c in enumerate(cols):
                x = df[c].to_numpy()
                periods = len(x) // n
                x = x[a.transient_periods * n : periods * n].reshape(-1, n)
                target[:, i, j] = (np.fft.rfft(x, axis=1)[:, k]).mean(axis=0)
    G = np.einsum("fij,fjk->fik", Y, np.linalg.inv(U))  # per line G = Y U^-1
    if a.out:
        json.dump({"re": G.real.tolist(), "im": G.imag.tolist()}, open(a.out, "w"))
    compute, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    diff = float("nan")
    if a.check:
        f = json.load(open(a.check))
        r = np.array(f["re"]) + 1j * np.array(f["im"])  # [out][in][line]
        ours = np.transpose(r, (2, 0, 1))
        diff = float(np.max(np.abs(ours - G) / np.abs(G)))
    print(f"compute_s={compute:.4f} cpu_s={cpu:.4f} max_rel_diff={diff:.3e}")


if __name__ == "__main__":
    sys.exit(main())
