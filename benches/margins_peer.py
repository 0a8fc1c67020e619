"""python-control's margins on the same lines as frfkit's (examples/margin_accuracy.rs).

Reads the cases the example wrote (lines, true crossings, frfkit's errors), runs
control.stability_margins on an FRD of each case's lines (python-control interpolates the FRD
with a cubic spline, smooth=True) and prints the median and worst absolute errors of the
critical phase margin (smallest |PM|) and gain margin (nearest 0 dB) of both tools per grid.

    python3 benches/margins_peer.py OUT.json      (just bench-margins)

With `--loop FRF.json GAIN F_I [--out peer.json]` it is instead the timed peer of `frfkit
loopshape FRF.json --loop 1="GAIN * pi(F_I)"` (benches/bench_peers.py): the loop
L = P·GAIN·(s/ω_i + 1)/s on the FRF's lines, python-control's stability_margins of its FRD,
`compute_s=` after imports and the critical phase margin and its frequency with --out.
"""
import json
import math
import sys
import time
import warnings

import numpy as np
import control


def critical(gc, pc):
    pm = min((c[1] for c in gc), key=abs, default=None)
    gm = min((c[1] for c in pc), key=abs, default=None)
    return pm, gm


def err(got, true):
    if true is None:
        return 0.0 if got is None or not math.isfinite(got) else math.inf
    if got is None or not math.isfinite(got):
        return math.inf
    return abs(got - true)


def main(path):
    cases = json.load(open(path))["cases"]
    rows = {}
    for c in cases:
        f = np.array(c["freq_hz"])
        l = np.array(c["re"]) + 1j * np.array(c["im"])
        frd = control.frd(l, 2 * np.pi * f)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gm, pm, _sm, _wpc, _wgc, _wms = control.stability_margins(frd)
        pm0, gm0 = critical(c["true_gain_crossings"], c["true_phase_crossings"])
        gm_db = 20 * math.log10(gm) if gm is not None and math.isfinite(gm) and gm > 0 else None
        r = rows.setdefault(c["grid"], {"pc_pm": [], "pc_gm": [], "fk_pm": [], "fk_gm": [], "cov": 0, "n": 0})
        r["pc_pm"].append(err(pm if math.isfinite(pm) else None, pm0))
        r["fk_pm"].append(c["frfkit"]["pm_error_deg"])
        if gm0 is not None:
            r["pc_gm"].append(err(gm_db, gm0))
            r["fk_gm"].append(c["frfkit"]["gm_error_db"])
        r["cov"] += int(c["frfkit"]["covered"])
        r["n"] += 1
    print(f"python-control {control.__version__}, numpy {np.__version__}")
    print("| grid | loops | PM error median / worst (°): frfkit | python-control | GM error median / worst (dB): frfkit | python-control | frfkit grid-error estimate covers |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for g, r in rows.items():
        def mw(v):
            return f"{np.median(v):.2g} / {max(v):.2g}"
        print(f"| {g} | {r['n']} | {mw(r['fk_pm'])} | {mw(r['pc_pm'])} | {mw(r['fk_gm'])} | {mw(r['pc_gm'])} | {r['cov']}/{r['n']} |")


def timed_loop(frf_path, gain, f_i, out):
    t0 = time.perf_counter()
    d = json.load(open(frf_path))
    f = np.array(d["freq_hz"])
    p = np.array(d["re"][0][0]) + 1j * np.array(d["im"][0][0])
    s = 2j * np.pi * f
    loop = p * gain * (s / (2 * np.pi * f_i) + 1) / s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _sm, _wpc, wgc, _wms = control.stability_margins(control.frd(loop, 2 * np.pi * f))
    compute = time.perf_counter() - t0
    print(f"compute_s={compute:.6f} pm={pm!r} f_gc={wgc / (2 * np.pi)!r}")
    if out:
        json.dump({"phase_margin_deg": pm, "f_hz": wgc / (2 * np.pi)}, open(out, "w"))


if __name__ == "__main__":
    if sys.argv[1] == "--loop":
        timed_loop(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]),
                   sys.argv[6] if len(sys.argv) > 6 and sys.argv[5] == "--out" else None)
    else:
        main(sys.argv[1])
