"""H∞ mixed-sensitivity synthesis on large plants: `frfkit hinf` against python-control's
`mixsyn` (SLICOT SB10AD through slycot), paired (`just bench-hinf`).

    python3 benches/hinf_large.py [--states 50,100,200] [--pairs 2] [--dir target/bench-hinf]

For each size n, writes (once, kept in --dir) a seeded stable SISO plant of n/2 lightly damped
modes (natural frequencies log-spaced 0.1–100 rad/s, damping 0.05–0.35) as frfkit/model@1, and
synthesises K for ‖[W_S S; W_KS KS]‖∞ with W_S = (0.5 s + 1)/(s + 0.01) and W_KS = 0.1, in turn
A B A B …: `frfkit hinf` (γ bisection to 1e-4 relative, every accepted γ verified on the closed
loop) and python-control's `mixsyn` on the same matrices (SB10AD's own γ iteration, default
tolerance). Both whole processes are timed, JSON reading included; prints the median wall
times, the peak memory (GNU time), the pair-by-pair ratio frfkit/peer (below 1: frfkit faster)
and both γ. Nothing asserts a time: the ratios are what to quote.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

PEER = r"""
import json, sys
import numpy as np, control
d = json.load(open(sys.argv[1]))["state_space"]
g = control.ss(np.array(d["a"]), np.array(d["b"]), np.array(d["c"]), np.array(d["d"]))
ws = control.tf([0.5, 1], [1, 0.01])
wks = control.tf([0.1], [1])
k, cl, info = control.mixsyn(g, ws, wks)
print(f"{info[0]:.6f} {k.nstates}")
"""


def gen(n, path):
    import numpy as np

    rng = np.random.default_rng(n)
    a = np.zeros((n, n))
    w = np.logspace(-1, 2, n // 2)
    for i in range(n // 2):
        z = 0.05 + 0.3 * rng.random()
        s = np.sqrt(1 - z * z)
        a[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = [[-z * w[i], w[i] * s], [-w[i] * s, -z * w[i]]]
    b = rng.standard_normal((n, 1))
    c = rng.standard_normal((1, n)) * np.sqrt(w.repeat(2))[None, :] / np.sqrt(n)
    doc = {
        "schema": "frfkit/model@1",
        "domain": "continuous",
        "inputs": ["u"],
        "outputs": ["y"],
        "state_space": {"a": a.tolist(), "b": b.tolist(), "c": c.tolist(), "d": [[0.0]]},
    }
    with open(path, "w") as f:
        json.dump(doc, f)


def run(cmd):
    t = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr}")
    dt = time.perf_counter() - t
    mib = int(p.stderr.strip().splitlines()[-1]) / 1024
    return dt, mib, p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", default="50,100,200")
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--dir", default=os.path.join(ROOT, "target", "bench-hinf"))
    a = ap.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    exe = os.path.join(ROOT, "target", "release", "frfkit")
    peer = os.path.join(a.dir, "peer.py")
    with open(peer, "w") as f:
        f.write(PEER)
    print("| states | frfkit hinf | python-control mixsyn (SLICOT) | ratio | peak MiB frfkit / peer | γ frfkit / peer |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n in [int(s) for s in a.states.split(",")]:
        plant = os.path.join(a.dir, f"g{n}.json")
        if not os.path.exists(plant):
            gen(n, plant)
        ours = [exe, "hinf", plant, "--ws", "tf(0.5, 1; 1, 0.01)", "--wks", "0.1", "-o", os.path.join(a.dir, f"k{n}.json")]
        theirs = [sys.executable, peer, plant]
        ta, tb, ratios = [], [], []
        for _ in range(a.pairs):
            x, ma, pa = run(ours)
            y, mb, pb = run(theirs)
            ta.append(x)
            tb.append(y)
            ratios.append(x / y)
        g_ours = json.load(open(os.path.join(a.dir, f"k{n}.json")))
        gamma = g_ours.get("synthesis", {}).get("gamma")
        if gamma is None:
            text = pa.stderr
            i = text.find("controller at γ = ")
            gamma = float(text[i + len("controller at γ = ") :].split()[0]) if i >= 0 else float("nan")
        g_peer = float(pb.stdout.split()[0])
        print(
            f"| {n} | {statistics.median(ta):.2f} s | {statistics.median(tb):.2f} s | "
            f"{statistics.median(ratios):.3f} | {ma:.0f} / {mb:.0f} | {gamma:.6f} / {g_peer:.6f} |"
        )


if __name__ == "__main__":
    main()
