//! Write an experiment CSV as an MCAP log for benchmarks and tests of the MCAP reader:
//! three JSON channels of two fields each (`rig` {pp_ref, ps_ref}, `valves` {up, us},
//! `sensors` {pp, ps}), zstd chunks, log time = t, with a summary (indexed) or without one.
//!
//!     cargo run --release --example csv_to_mcap -- IN.csv OUT.mcap [--repeat R] [--no-summary]
//!
//! `--repeat R` writes the record R times back to back (times continued), for records longer
//! than the CSV.

#[path = "support/mcap_log.rs"]
mod mcap_log;

use frfkit::io::experiment::read_experiment;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (input, output) = (Path::new(&args[1]), Path::new(&args[2]));
    let repeat: usize = args.iter().position(|a| a == "--repeat").map_or(1, |i| args[i + 1].parse().unwrap());
    let summary = !args.iter().any(|a| a == "--no-summary");
    let e = read_experiment(input, None).unwrap();
    mcap_log::write_mcap(&e, output, summary, repeat);
}
