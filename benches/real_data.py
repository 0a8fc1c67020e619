#!/usr/bin/env python3
"""Public measurement data for `just real-data` (cli-tests/real_data.rs, run with --ignored).

The measured accelerances of a free beam that ship with pyuff (github.com/ladisk/pyuff,
data/meas_point_1.txt … meas_point_3.txt, MIT licence; Janko Slavič's group, University of
Ljubljana): one response point, three excitation points, 0…1000 Hz in 1 Hz lines, complex
accelerance. The data are not in this repository (they are pyuff's); give the directory of a
checkout's data/ (`git clone https://github.com/ladisk/pyuff`).

Writes to OUT: beam-accelerance.csv (an frfkit FRF table: the three measurements as outputs
a1, a2, a3 of one input f, by reciprocity; DC left out) and beam-pyema.json (the natural
frequencies and damping ratios of the six modes in 30–1000 Hz by another tool, pyEMA's
least-squares complex frequency method (LSCF), polynomial orders up to 60, the poles nearest to
the peaks picked).

    python3 benches/real_data.py PYUFF_DATA_DIR OUT     (pip install pyEMA)
"""
import json
import os
import sys

import numpy as np
import pyEMA

src, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
m = [np.genfromtxt(os.path.join(src, f"meas_point_{i}.txt"), dtype=complex) for i in (1, 2, 3)]
f = np.arange(0, len(m[0]), dtype=float)
with open(os.path.join(out, "beam-accelerance.csv"), "w") as fh:
    fh.write("freq_hz," + ",".join(f"a{i}/f.re,a{i}/f.im" for i in (1, 2, 3)) + "\n")
    for k in range(1, len(f)):
        fh.write(repr(float(f[k])) + "," + ",".join(f"{float(x[k].real)!r},{float(x[k].imag)!r}" for x in m) + "\n")
model = pyEMA.Model(frf=np.array(m), freq=f, lower=30, upper=1000, pol_order_high=60, frf_form="accelerance")
model.get_poles(show_progress=False)
model.select_closest_poles([52, 142, 279, 460, 687, 959])
ref = {
    "tool": f"pyEMA {pyEMA.__version__} LSCF",
    "band_hz": [30, 1000],
    "f_hz": [float(v) for v in model.nat_freq],
    "zeta": [float(v) for v in model.nat_xi],
}
with open(os.path.join(out, "beam-pyema.json"), "w") as fh:
    json.dump(ref, fh, indent=2)
    fh.write("\n")
print(f"wrote {out}/beam-accelerance.csv and {out}/beam-pyema.json ({ref['tool']})")
