set shell := ["bash", "-cu"]

# frfkit recipes. Nothing in the README depends on `just`; these are shortcuts.

# Run the whole test suite (what CI runs after fmt and clippy)
test:
    cargo test --release

# Formatting and lints, as CI checks them
lint:
    cargo fmt --check
    cargo clippy --all-targets --release -- -D warnings

# Run every stage on the embedded fixture data into ./frfkit-demo
demo:
    cargo run --release -- demo

# Regenerate the committed fixtures from the demo (deterministic; CI checks they agree)
fixtures:
    rm -rf target/fixtures-demo
    cargo run --release -- demo --out target/fixtures-demo
    cp target/fixtures-demo/second-order/{plant.json,signal.json,experiment.csv.gz,true-frf.json,estimated-frf.json,fitted-model.json,realized-model.json} fixtures/second-order/
    cp target/fixtures-demo/hydraulics/{plant.json,controller.json,signal-identity.json,signal-hadamard.json,true-frf.json,estimated-frf.json,fitted-model.json,decoupling.json,loopshape.json,loopshape-tuned.json,loopshape-hinf.json,controller-slc.json,controller-slc-1khz.json,controller-slc-1khz.c,controller-slc-1khz.h,estimated-frf-identity.json,estimated-frf-hadamard.json,uncertainty.json,robust-check.json} fixtures/hydraulics/
    cp target/fixtures-demo/hydraulics/closed-loop-*.csv.gz target/fixtures-demo/hydraulics/plant-r*.json fixtures/hydraulics/
    for r in 0.60 2.10; do mkdir -p fixtures/hydraulics/r$r && cp target/fixtures-demo/hydraulics/r$r/{true-frf.json,estimated-frf-identity.json,estimated-frf-hadamard.json} fixtures/hydraulics/r$r/; done
    cp target/fixtures-demo/variator/{params.json,kappa-true.json,signal.json,variator.json} target/fixtures-demo/variator/frf-rs*.json fixtures/variator/
    python3 -c "import mcap, zstandard, lz4" 2>/dev/null || python3 -m pip install --quiet mcap zstandard lz4
    python3 fixtures/mcap/write_fixture.py
    python3 -c "import mcap_ros2, mcap_protobuf, google.protobuf" 2>/dev/null || python3 -m pip install --quiet mcap-ros2-support mcap-protobuf-support protobuf
    python3 fixtures/mcap/write_ros2_protobuf.py
    python3 -c "import scipy" 2>/dev/null || python3 -m pip install --quiet scipy
    python3 fixtures/mat/write_fixture.py
    python3 fixtures/mat/write_experiment.py
    python3 -c "import pyuff" 2>/dev/null || python3 -m pip install --quiet pyuff
    python3 fixtures/uff/write_fixture.py
    python3 -c "import asammdf" 2>/dev/null || python3 -m pip install --quiet asammdf
    python3 fixtures/mdf/write_fixture.py
    du -ch fixtures | tail -1

# Regenerate the demo and compare every committed JSON fixture with it (frfkit compare, exact)
regress:
    cargo build --release
    rm -rf target/regress
    ./target/release/frfkit demo --out target/regress
    for f in fixtures/*/*.json; do rel="${f#fixtures/}"; ./target/release/frfkit compare "$f" "target/regress/$rel" --rtol 0 --show 5 || exit 1; done

# The .mat export read back by scipy.io.loadmat, equal to the JSON (issue 22); the test suite holds
# the export's bytes to scipy.io.savemat's (fixtures/mat/frf-scipy.mat)
mat-check:
    python3 -c "import scipy" 2>/dev/null || python3 -m pip install --quiet scipy
    cargo build --release
    for f in fixtures/second-order/estimated-frf.json fixtures/hydraulics/estimated-frf.json fixtures/hydraulics/fitted-model.json fixtures/second-order/fitted-model.json; do ./target/release/frfkit convert "$f" -o target/check.mat -q && python3 fixtures/mat/check_loadmat.py "$f" target/check.mat || exit 1; done

# Man pages (frfkit.1 and one per subcommand) into target/man
man:
    cargo run --release -- man --out target/man

# Throughput and peak-memory benchmarks on thesis-sized data (1000 s at 1 kHz, 100 periods),
# with the pandas + numpy equivalent of estimate-frf timed in the same run
bench:
    python3 -c "import pandas, numpy" 2>/dev/null || python3 -m pip install --quiet pandas numpy || true
    cargo bench --bench throughput

# frfkit against pandas + numpy on thesis-sized data (2x2 closed loop, 2 x 10^6 rows as CSV,
# .csv.gz and MCAP), fit against vector fitting + scipy least_squares (order 8, 2000 lines),
# Welch H1 against scipy.signal.csd and margins against python-control, paired runs, median times, peak memory and frfkit/peer ratios printed
# and the floor of reading the same files (examples/csv_floor.rs); `just bench-peers 5 fit` runs the cases whose
# label contains "fit", `just bench-peers 5 floor` the floor alone
bench-peers pairs="5" only="":
    python3 -c "import pandas, numpy, scipy, control" 2>/dev/null || python3 -m pip install --quiet pandas numpy scipy control
    cargo build --release --bins --examples
    python3 benches/bench_peers.py --pairs {{pairs}} --only "{{only}}"

# Margins from sparse lines: frfkit against python-control's stability_margins on the same lines
# Large state-space models: model bode on 500 and 1500 states beside python-control (with slycot
# when it installs), paired; docs/benchmarks.md
bench-hinf states="50,100,200" pairs="2":
    python3 -c "import control, numpy" 2>/dev/null || python3 -m pip install --quiet control numpy
    python3 -c "import slycot" 2>/dev/null || python3 -m pip install --quiet slycot || true
    cargo build --release --bins
    python3 benches/hinf_large.py --states {{states}} --pairs {{pairs}}

bench-large states="500,1500" pairs="2":
    python3 -c "import control, numpy" 2>/dev/null || python3 -m pip install --quiet control numpy
    python3 -c "import slycot" 2>/dev/null || python3 -m pip install --quiet slycot || true
    cargo build --release --bins
    python3 benches/large_models.py --states {{states}} --pairs {{pairs}}

# The extreme-value family at length: 400 seeded cases of channels scaled over 2^-230..2^230 or
# one sample of +-1e-300..1e300 through every periodic and H1 estimator (12 in the test command)
extremes cases="400":
    FRFKIT_EXTREME_CASES={{cases}} cargo test --release --test cli extremes::

bench-margins:
    python3 -c "import control, scipy" 2>/dev/null || python3 -m pip install --quiet control scipy
    cargo run --release --example margin_accuracy -- target/margin-cases.json
    python3 benches/margins_peer.py target/margin-cases.json

# Fuzz every reader target (csv, mcap, mat, mdf, frf-text, json, expr) for SECONDS each with libFuzzer (cargo fuzz on
# the nightly toolchain, or stable with RUSTC_BOOTSTRAP). New inputs collect in target/fuzz-corpus;
# a crash is saved under fuzz/artifacts/TARGET: copy it to fuzz/regressions/TARGET/ (replayed by
# `cargo test`), fix, and rerun. Memory per run is capped at 2 GiB, each input at 10 s.
fuzz seconds="60":
    command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz
    if rustup toolchain list | grep -q '^nightly'; then tc=+nightly; else tc=; export RUSTC_BOOTSTRAP=1; fi; \
    cargo $tc fuzz build -O --debug-assertions && \
    for t in csv mcap mat mdf frf-text json expr; do \
        mkdir -p target/fuzz-corpus/$t fuzz/artifacts/$t; \
        TMPDIR=${TMPDIR:-/dev/shm} fuzz/target/$(rustc -vV | sed -n 's/^host: //p')/release/$t target/fuzz-corpus/$t fuzz/corpus/$t \
            -max_total_time={{seconds}} -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 -artifact_prefix=fuzz/artifacts/$t/ || exit 1; \
    done
    # the extreme-value family (issue 37): 400 seeded cases through every estimator
    FRFKIT_EXTREME_CASES=400 cargo test --release --test cli extremes::

# Public measurement data against another tool (issue 36): pyuff's measured free-beam
# accelerances (MIT; not redistributed here: give the data/ directory of a checkout of
# github.com/ladisk/pyuff) fitted by frfkit and by pyEMA's LSCF; runs cli-tests/real_data.rs
real-data dir:
    python3 -c "import pyEMA" 2>/dev/null || python3 -m pip install --quiet pyEMA
    python3 benches/real_data.py {{dir}} target/real-data
    cargo test --release --test cli real_data -- --ignored

# The fit's never-panic property (issue 36) over CASES random lightly damped structures with
# noise, orders 2-40, relative degrees 0-2 and 100-2000 lines (the test command runs 24 cases
# of 100-600 lines)
fit-proptest cases="500":
    PROPTEST_CASES={{cases}} cargo test --release --test unit fit::tests::never_panics -- --nocapture

# Rewrite the committed seed corpus fuzz/corpus from the fixtures (the MAT-file seeds are
# scipy's, written by `just fixtures`)
fuzz-seeds:
    rm -rf fuzz/corpus/csv fuzz/corpus/mcap fuzz/corpus/json fuzz/corpus/expr fuzz/corpus/frf-text
    cargo test --release --test unit write_seed_corpus -- --ignored
