"""frfkit against its Python peers, paired, on thesis-sized data (`just bench-peers`).

    python3 benches/bench_peers.py [--pairs 5] [--dir target/bench-peers] [--frfkit target/release/frfkit]

Generates (once, kept in --dir) the 2×2 closed-loop experiment of the benchmarks — 1000 s at
1 kHz, 100 periods of 10 s, two excitation directions, seeded noise — as plain CSV, .csv.gz
and MCAP (zstd, JSON channels). Then, for each format, runs `frfkit estimate-frf` (indirect)
and the pandas + numpy peer (benches/peers.py) in turn, A B A B …, and `frfkit fit` (order 8,
2000 lines) against vector fitting + scipy.optimize.least_squares (benches/fit_peer.py, where
scipy is installed; the difference column is then that of the cost and the poles), and the
Welch H1 estimate of a 4·10⁶-sample random record against pandas + scipy.signal.csd
(benches/welch_peer.py), and `loopshape`'s margins of a loop on the fit's 2000 lines against
python-control's stability_margins (benches/margins_peer.py --loop; difference: the critical
phase margin, relative — noisy lines, interpolated differently). `--only
fit` (or `csv`, `siso`...) runs the cases whose label contains that word. Prints per case the
median wall and CPU seconds, the peak memory of each and the medians of the pair-by-pair
ratios frfkit/peer (below 1: frfkit faster): whole process to whole process (wall, CPU), and
frfkit's whole process to the peer's time after imports ("vs compute", what issue 21's ⅓
floor is stated against). Before timing, the two estimates are compared
(largest relative difference over all elements and lines). Whole processes are timed, Python's
start-up and imports included; the peer also prints its time after imports (`compute`).
Last, the floor (`--only floor` alone): examples/csv_floor.rs times each step any reader of
the same files must take (hash, inflate or zstd, splitting and exact parsing), one thread,
data in memory — what no implementation on this machine can go under.
Nothing here asserts a time: the machine is noisy, the ratios are what to quote.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd, **kw):
    """Run `cmd`; (wall s, cpu s, peak MiB, stdout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    # ru_maxrss of children is the largest so far, not this one's: measured separately below
    return wall, cpu, p.stdout


def peak_mib(cmd):
    """Peak RSS of one run of `cmd` (GNU time), or NaN."""
    try:
        p = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, capture_output=True, text=True)
        return int(p.stderr.strip().splitlines()[-1]) / 1024
    except (OSError, ValueError, IndexError):
        return float("nan")


def generate(fk, d):
    sig = os.path.join(d, "sig.json")
    if not os.path.exists(sig):
        run([fk, "design-signal", "--fs", "1000", "--period-s", "10", "--periods", "100",
             "--lines", "0.1:0.1:1.5,2:15", "--profile", "prop-f", "--channels", "2",
             "--directions", "identity", "--names", "pp_ref,ps_ref", "--offset", "7,15",
             "-o", os.path.join(d, "sig"), "-q"])
    plant = os.path.join(ROOT, "fixtures", "hydraulics", "plant.json")
    controller = os.path.join(ROOT, "fixtures", "hydraulics", "controller.json")
    for e in (1, 2):
        base = os.path.join(d, f"exp{e}")
        if not os.path.exists(base + ".csv"):
            run([fk, "simulate", "--plant", plant, "--controller", controller,
                 "--reference", os.path.join(d, f"sig-d{e}.csv"), "--signal", sig,
                 "--noise", "0.01", "--seed", str(e), "-o", base + ".csv", "-q"])
        if not os.path.exists(base + ".csv.gz"):
            run([fk, "simulate", "--plant", plant, "--controller", controller,
                 "--reference", os.path.join(d, f"sig-d{e}.csv"), "--signal", sig,
                 "--noise", "0.01", "--seed", str(e), "-o", base + ".csv.gz", "-q"])
        if not os.path.exists(base + ".mcap"):
            ex = os.path.join(ROOT, "target", "release", "examples", "csv_to_mcap")
            run([ex, base + ".csv", base + ".mcap"])
    return sig


def max_rel_diff(a_path, peer_out):
    a = json.load(open(a_path))
    b = json.load(open(peer_out))
    worst = 0.0
    for o in range(len(a["re"])):
        for i in range(len(a["re"][o])):
            for l in range(len(a["re"][o][i])):
                ga = complex(a["re"][o][i][l], a["im"][o][i][l])
                gb = complex(b["re"][l][o][i], b["im"][l][o][i])
                worst = max(worst, abs(ga - gb) / abs(gb))
    return worst


def fit_diff(a_path, peer_out):
    """Largest relative difference of the cost V and of the poles (sorted by magnitude)."""
    fit = json.load(open(a_path))["fit"]
    peer = json.load(open(peer_out))
    ours = sorted((complex(p["re"], p["im"]) for p in fit["poles"]
                   if p["im"] >= 0), key=abs)
    theirs = sorted((complex(r, i) for r, i in zip(peer["poles_re"], peer["poles_im"])), key=abs)
    if len(ours) != len(theirs):
        return float("inf")
    worst = abs(fit["cost"] - peer["cost"]) / peer["cost"]
    for x, y in zip(ours, theirs):
        worst = max(worst, abs(x - y) / abs(y))
    return worst


def welch_diff(a_path, peer_out):
    """Largest relative difference of H1 at the lines both report (frfkit leaves out DC and
    Nyquist)."""
    a = json.load(open(a_path))
    b = json.load(open(peer_out))
    theirs = {f: complex(r, i) for f, r, i in zip(b["freq_hz"], b["re"], b["im"])}
    worst, seen = 0.0, 0
    for l, f in enumerate(a["freq_hz"]):
        if f in theirs:
            g = complex(a["re"][0][0][l], a["im"][0][0][l])
            worst = max(worst, abs(g - theirs[f]) / abs(theirs[f]))
            seen += 1
    return worst if seen == len(a["freq_hz"]) else float("inf")


def margin_diff(a_path, peer_out):
    """Relative difference of the critical phase margin (noisy lines: the two interpolate
    differently; the accuracy comparison is `just bench-margins`)."""
    ours = json.load(open(a_path))["loops"][0]["per_frf"][0]["phase_margin"]["phase_margin_deg"]
    theirs = json.load(open(peer_out))["phase_margin_deg"]
    return abs(ours - theirs) / abs(theirs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--only", default="", help="run only the cases whose label contains this")
    ap.add_argument("--dir", default=os.path.join(ROOT, "target", "bench-peers"))
    ap.add_argument("--frfkit", default=os.path.join(ROOT, "target", "release", "frfkit"))
    a = ap.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    fk, d = a.frfkit, a.dir
    sig = generate(fk, d) if a.only in ("", "csv", "gz", "mcap", "siso", "2x2", "floor") else None
    try:
        scipy_version = f" + scipy {__import__('scipy').__version__}"
    except ImportError:
        scipy_version = ""
    print(f"frfkit vs pandas {__import__('pandas').__version__} + numpy {__import__('numpy').__version__}"
          f"{scipy_version}, "
          f"{a.pairs} pairs, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M')}")
    print(f"{'case':<38} {'frfkit wall':>11} {'cpu':>6} {'MiB':>5} | {'peer wall':>9} {'cpu':>6} "
          f"{'compute':>7} {'MiB':>5} | {'wall ratio':>10} {'cpu ratio':>9} {'vs compute':>10} | max rel diff")
    cases = []
    for ext in ("csv", "csv.gz", "mcap"):
        files = [os.path.join(d, f"exp{e}.{ext}") for e in (1, 2)]
        names = (["valves.up,valves.us", "sensors.pp,sensors.ps", "rig.pp_ref,rig.ps_ref"] if ext == "mcap"
                 else ["up,us", "pp,ps", "pp_ref,ps_ref"])
        out = os.path.join(d, f"frfkit-{ext}.json")
        ours = [fk, "estimate-frf", *files, "--signal", sig, "--inputs", names[0],
                "--outputs", names[1], "--references", names[2], "-q", "-o", out]
        peer_out = os.path.join(d, f"peer-{ext}.json")
        if ext == "mcap":
            # the peer reads the same data as CSV (pandas has no MCAP reader)
            pfiles = [os.path.join(d, f"exp{e}.csv") for e in (1, 2)]
            label = "2x2 indirect, MCAP (peer: the CSV)"
        else:
            pfiles = files
            label = f"2x2 indirect, 2 x 1e6 rows .{ext}"
        peer = [sys.executable, os.path.join(HERE, "peers.py"), sig, *pfiles,
                "--inputs", "up,us", "--outputs", "pp,ps", "--out", peer_out]
        cases.append((label, ours, out, peer, peer_out))
    # SISO: one file, G = Y/U at the lines (direct)
    out, peer_out = os.path.join(d, "frfkit-siso.json"), os.path.join(d, "peer-siso.json")
    cases.append(("SISO direct, 1e6 rows .csv",
                  [fk, "estimate-frf", os.path.join(d, "exp1.csv"), "--signal", sig, "--inputs", "up",
                   "--outputs", "pp", "--method", "direct", "-q", "-o", out], out,
                  [sys.executable, os.path.join(HERE, "peers.py"), sig, os.path.join(d, "exp1.csv"),
                   "--inputs", "up", "--outputs", "pp", "--out", peer_out], peer_out))
    # fit: order 8, 2000 lines, against vector fitting + scipy.optimize.least_squares
    frf8 = os.path.join(d, "fit-order8.frf.json")
    if not os.path.exists(frf8):
        run([sys.executable, os.path.join(HERE, "fit_peer.py"), "--make", frf8])
    out, peer_out = os.path.join(d, "frfkit-fit.json"), os.path.join(d, "peer-fit.json")
    fit_case = ("fit order 8, 2000 lines (VF+scipy)",
                [fk, "fit", frf8, "--order", "8", "-q", "-o", out], out,
                [sys.executable, os.path.join(HERE, "fit_peer.py"), frf8, "--order", "8", "--out", peer_out],
                peer_out)
    # Welch H1 on a 4·10⁶-sample random record, against pandas + scipy.signal.csd / welch
    rec = os.path.join(d, "random-4e6.csv")
    out, peer_out = os.path.join(d, "frfkit-welch.json"), os.path.join(d, "peer-welch.json")
    welch_case = ("Welch H1, 4e6 samples .csv (scipy)",
                  [fk, "estimate-frf", rec, "--inputs", "u", "--outputs", "y", "--method", "h1",
                   "--segment-samples", "4096", "-q", "-o", out], out,
                  [sys.executable, os.path.join(HERE, "welch_peer.py"), rec, "--segment", "4096",
                   "--out", peer_out], peer_out)
    try:
        import scipy  # noqa: F401
        cases.append(fit_case)
        try:
            import control  # noqa: F401
            out, peer_out = os.path.join(d, "frfkit-margins.json"), os.path.join(d, "peer-margins.json")
            cases.append(("margins, 2000 lines (python-control)",
                          [fk, "loopshape", frf8, "--loop", "1=0.3 * pi(0.25)", "-q", "-o", out], out,
                          [sys.executable, os.path.join(HERE, "margins_peer.py"), "--loop", frf8, "0.3",
                           "0.25", "--out", peer_out], peer_out))
        except ImportError:
            print("margins: not run (python-control is not installed; `just bench-peers` installs it)")
        if a.only in ("", "welch", "h1"):
            if not os.path.exists(rec):
                run([sys.executable, os.path.join(HERE, "welch_peer.py"), "--make", rec])
            cases.append(welch_case)
    except ImportError:
        print("fit, Welch: not run (scipy is not installed; `just bench-peers` installs it)")
    for label, ours, out, peer, peer_out in cases:
        if a.only not in label.lower():
            continue
        run(ours)
        run(peer)
        if ours[1] == "fit":
            diff = fit_diff(out, peer_out)
        elif ours[1] == "loopshape":
            diff = margin_diff(out, peer_out)
        elif "h1" in ours:
            diff = welch_diff(out, peer_out)
        else:
            diff = max_rel_diff(out, peer_out)
        rows = []
        for _ in range(a.pairs):
            wa, ca, _ = run(ours)
            wb, cb, text = run(peer)
            compute = float(text.split("compute_s=")[1].split()[0])
            rows.append((wa, ca, wb, cb, compute))
        med = lambda k: statistics.median(r[k] for r in rows)
        ratio_w = statistics.median(r[0] / r[2] for r in rows)
        ratio_c = statistics.median(r[1] / r[3] for r in rows)
        ratio_k = statistics.median(r[0] / r[4] for r in rows)
        print(f"{label:<38} {med(0):>10.3f}s {med(1):>6.2f} {peak_mib(ours):>5.0f} | {med(2):>8.3f}s "
              f"{med(3):>6.2f} {med(4):>7.3f} {peak_mib(peer):>5.0f} | {ratio_w:>10.2f} {ratio_c:>9.2f} "
              f"{ratio_k:>10.2f} | {diff:.1e}")
    # the floor: each unavoidable step of reading the same files timed alone (examples/csv_floor.rs)
    if a.only in ("", "floor"):
        floor = os.path.join(ROOT, "target", "release", "examples", "csv_floor")
        if not os.path.exists(floor):
            print("floor: not run (cargo build --release --examples builds it)")
            return
        for ext in ("csv", "csv.gz", "mcap"):
            print(f"\nfloor of the 2x2 case's .{ext} files (single thread, data in memory, best of 3):")
            sys.stdout.flush()
            subprocess.run([floor, *[os.path.join(d, f"exp{e}.{ext}") for e in (1, 2)]], check=True)


if __name__ == "__main__":
    main()
