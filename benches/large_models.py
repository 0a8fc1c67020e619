"""Large state-space models: `frfkit model bode` against python-control, paired (`just bench-large`).

    python3 benches/large_models.py [--states 500,1500] [--points 1000] [--pairs 2] [--dir target/bench-large]

For each size n, writes (once, kept in --dir) a seeded random stable SISO model
(A = randn/√n − 2I) as frfkit/model@1, then runs in turn, A B A B …, `frfkit model bode`
(--points log-spaced lines 0.01–100 Hz) and python-control's `frequency_response` on the same
matrices (with slycot when installed: SLICOT TB05AD, the Hessenberg method frfkit also uses;
without it python-control solves a dense system per point). Both whole processes are timed,
JSON reading included; prints the median wall times, the peak memory (GNU time) and the
pair-by-pair ratio frfkit/peer (below 1: frfkit faster), and the largest relative difference of
the two responses. Nothing asserts a time: the ratios are what to quote.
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
import json, sys, time
import numpy as np, control
t0 = time.perf_counter()
d = json.load(open(sys.argv[1]))["state_space"]
g = control.ss(np.array(d["a"]), np.array(d["b"]), np.array(d["c"]), np.array(d["d"]))
f = np.logspace(-2, 2, int(sys.argv[2]))
r = g.frequency_response(2 * np.pi * f)
np.save(sys.argv[3], np.asarray(r.complex).ravel())
print(f"{time.perf_counter() - t0:.3f}")
"""


def timed(cmd):
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr}")
    return time.perf_counter() - t


def peak_mib(cmd):
    try:
        p = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, capture_output=True, text=True)
        return int(p.stderr.strip().splitlines()[-1]) / 1024
    except (OSError, ValueError, IndexError):
        return float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", default="500,1500")
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--dir", default=os.path.join(ROOT, "target", "bench-large"))
    ap.add_argument("--frfkit", default=os.path.join(ROOT, "target", "release", "frfkit"))
    a = ap.parse_args()
    import numpy as np
    import control
    try:
        import slycot  # noqa: F401
        peer_name = f"python-control {control.__version__} + slycot"
    except ImportError:
        peer_name = f"python-control {control.__version__} (no slycot)"
    os.makedirs(a.dir, exist_ok=True)
    peer_py = os.path.join(a.dir, "peer.py")
    with open(peer_py, "w") as f:
        f.write(PEER)
    print(f"model bode, {a.points} points, against {peer_name}")
    print(f"{'states':>7} {'frfkit s':>9} {'peer s':>8} {'ratio':>6} {'frfkit MiB':>10} {'peer MiB':>9} {'max rel diff':>13}")
    for n in [int(s) for s in a.states.split(",")]:
        model = os.path.join(a.dir, f"ss{n}.json")
        if not os.path.exists(model):
            rng = np.random.default_rng(n)
            A = rng.standard_normal((n, n)) / np.sqrt(n) - 2 * np.eye(n)
            body = {"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
                    "state_space": {"a": A.tolist(), "b": rng.standard_normal((n, 1)).tolist(),
                                    "c": rng.standard_normal((1, n)).tolist(), "d": [[0.0]]}}
            with open(model, "w") as f:
                json.dump(body, f)
        out = os.path.join(a.dir, f"ss{n}.frf.json")
        npy = os.path.join(a.dir, f"ss{n}.npy")
        fk = [a.frfkit, "model", "bode", model, "--fmin", "0.01", "--fmax", "100", "--points", str(a.points),
              "-o", out, "-q"]
        peer = [sys.executable, peer_py, model, str(a.points), npy]
        tf, tp, ratios = [], [], []
        for _ in range(a.pairs):
            x, y = timed(fk), timed(peer)
            tf.append(x)
            tp.append(y)
            ratios.append(x / y)
        with open(out) as f:
            d = json.load(f)
        g = np.array(d["re"]).ravel() + 1j * np.array(d["im"]).ravel()
        p = np.load(npy)
        diff = float(np.max(np.abs(g - p) / np.abs(p)))
        print(f"{n:>7} {statistics.median(tf):>9.2f} {statistics.median(tp):>8.2f} {statistics.median(ratios):>6.2f} "
              f"{peak_mib(fk):>10.0f} {peak_mib(peer):>9.0f} {diff:>13.2e}")


if __name__ == "__main__":
    main()
