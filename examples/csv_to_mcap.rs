//! Write an experiment CSV as an MCAP log for benchmarks and tests of the MCAP reader:
//! three JSON channels of two fields each (`rig` {pp_ref, ps_ref}, `valves` {up, us},
//! `sensors` {pp, ps}), zstd chunks, log time = t, with a summary (indexed) or without one.
//!
//!     cargo run --release --example csv_to_mcap -- IN.csv OUT.mcap [--repeat R] [--no-summary]
//!
//! `--repeat R` writes the record R times back to back (times continued), for records longer
//! than the CSV.

use frfkit::io::experiment::read_experiment;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (input, output) = (Path::new(&args[1]), Path::new(&args[2]));
    let repeat: usize = args.iter().position(|a| a == "--repeat").map_or(1, |i| args[i + 1].parse().unwrap());
    let summary = !args.iter().any(|a| a == "--no-summary");
    let e = read_experiment(input, None).unwrap();
    let file = std::io::BufWriter::new(std::fs::File::create(output).unwrap());
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .emit_summary_records(summary)
        .emit_chunk_indexes(summary)
        .emit_statistics(summary)
        .emit_summary_offsets(summary)
        .create(file)
        .unwrap();
    let topics = [("rig", ["pp_ref", "ps_ref"]), ("valves", ["up", "us"]), ("sensors", ["pp", "ps"])];
    let ids: Vec<u16> = topics
        .iter()
        .map(|(t, _)| w.add_channel(0, t, "json", &std::collections::BTreeMap::new()).unwrap())
        .collect();
    let cols: Vec<[&[f64]; 2]> = topics.iter().map(|(_, f)| f.map(|c| e.column(c).unwrap())).collect();
    let dt_ns = (1e9 / e.fs_hz).round() as u64;
    for r in 0..repeat {
        for k in 0..e.len() {
            let t = ((r * e.len() + k) as u64) * dt_ns;
            for ((id, (_, f)), c) in ids.iter().zip(&topics).zip(&cols) {
                let h = mcap::records::MessageHeader {
                    channel_id: *id,
                    sequence: k as u32,
                    log_time: t,
                    publish_time: t,
                };
                let msg = format!("{{\"{}\": {}, \"{}\": {}}}", f[0], c[0][k], f[1], c[1][k]);
                w.write_to_known_channel(&h, msg.as_bytes()).unwrap();
            }
        }
    }
    w.finish().unwrap();
}
