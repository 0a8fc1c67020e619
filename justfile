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
    cp target/fixtures-demo/hydraulics/{plant.json,controller.json,signal-identity.json,signal-hadamard.json,true-frf.json,estimated-frf.json,fitted-model.json,decoupling.json,loopshape.json,loopshape-tuned.json,controller-slc.json,controller-slc-1khz.json,controller-slc-1khz.c,controller-slc-1khz.h,estimated-frf-identity.json,estimated-frf-hadamard.json,uncertainty.json,robust-check.json} fixtures/hydraulics/
    cp target/fixtures-demo/hydraulics/closed-loop-*.csv.gz target/fixtures-demo/hydraulics/plant-r*.json fixtures/hydraulics/
    for r in 0.60 2.10; do mkdir -p fixtures/hydraulics/r$r && cp target/fixtures-demo/hydraulics/r$r/{true-frf.json,estimated-frf-identity.json,estimated-frf-hadamard.json} fixtures/hydraulics/r$r/; done
    cp target/fixtures-demo/variator/{params.json,kappa-true.json,signal.json,variator.json} target/fixtures-demo/variator/frf-rs*.json fixtures/variator/
    python3 -c "import mcap, zstandard, lz4" 2>/dev/null || python3 -m pip install --quiet mcap zstandard lz4
    python3 fixtures/mcap/write_fixture.py
    du -ch fixtures | tail -1

# Regenerate the demo and compare every committed JSON fixture with it (frfkit compare, exact)
regress:
    cargo build --release
    rm -rf target/regress
    ./target/release/frfkit demo --out target/regress
    for f in fixtures/*/*.json; do rel="${f#fixtures/}"; ./target/release/frfkit compare "$f" "target/regress/$rel" --rtol 0 --show 5 || exit 1; done

# Man pages (frfkit.1 and one per subcommand) into target/man
man:
    cargo run --release -- man --out target/man

# Throughput and peak-memory benchmarks on thesis-sized data (1000 s at 1 kHz, 100 periods),
# with the pandas + numpy equivalent of estimate-frf timed in the same run
bench:
    python3 -c "import pandas, numpy" 2>/dev/null || python3 -m pip install --quiet pandas numpy || true
    cargo bench --bench throughput

# Margins from sparse lines: frfkit against python-control's stability_margins on the same lines
bench-margins:
    python3 -c "import control, scipy" 2>/dev/null || python3 -m pip install --quiet control scipy
    cargo run --release --example margin_accuracy -- target/margin-cases.json
    python3 benches/margins_peer.py target/margin-cases.json
