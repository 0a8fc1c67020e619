//! The CPU floor of reading an experiment CSV: each unavoidable step timed alone, single
//! threaded, on data already in memory (issue 21: "measure against the read+count floor").
//!
//!     cargo run --release --example csv_floor -- FILE.csv [FILE.csv ...]   (or .csv.gz, or .mcap)
//!
//! Steps: counting lines (`memchr`), SHA-256 of the bytes (the provenance hash), splitting
//! every line into its fields (`memchr2` over the whole buffer), and parsing every field to
//! the nearest double — once with `fast-float2` (Eisel–Lemire, the fastest exact parser we
//! know of in Rust) and once with frfkit's own `parse_number`. The fields are split before the
//! parse is timed, so the parse time holds no splitting; then both in one scan
//! (`fast-float2::parse_partial` at each field's start, the parser finding its end). Each step
//! runs three times; the best is printed. `benches/bench_peers.py --only floor` prints the same beside pandas' compute.
//!
//! Given `.mcap` files instead, it times what any reader of JSON channels must do: each chunk
//! decompressed in one call (`zstd::bulk`) and its CRC-32 checked, the message records walked,
//! SHA-256, and a minimal scan of each message's numbers (the text after every `:` up to `,`
//! or `}`, no JSON validation) parsed with `fast-float2`.

use std::time::Instant;

use sha2::Digest;

fn best<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut t_best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let t0 = Instant::now();
        let r = std::hint::black_box(f());
        t_best = t_best.min(t0.elapsed().as_secs_f64());
        out = Some(r);
    }
    (t_best, out.expect("ran"))
}

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        eprintln!("usage: csv_floor FILE.csv [FILE.csv ...]");
        std::process::exit(2);
    }
    let data: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).expect("readable file")).collect();
    if files.iter().all(|f| f.ends_with(".mcap")) {
        return mcap_floor(&data);
    }
    // .csv.gz: inflate timed alone, then the CSV steps on the inflated text (SHA-256 stays
    // over the file's own bytes, as frfkit's provenance has it)
    let gz = files.iter().all(|f| f.ends_with(".gz"));
    let t_inflate = if gz {
        best(|| {
            data.iter()
                .map(|d| {
                    let mut out = Vec::new();
                    std::io::Read::read_to_end(&mut flate2::read::MultiGzDecoder::new(&d[..]), &mut out)
                        .expect("a gzip file");
                    out.len()
                })
                .sum::<usize>()
        })
        .0
    } else {
        0.0
    };
    let (t_sha, _) = best(|| data.iter().map(|d| sha2::Sha256::digest(d)[0]).fold(0u8, |a, b| a ^ b));
    let data: Vec<Vec<u8>> = if gz {
        data.iter()
            .map(|d| {
                let mut out = Vec::new();
                std::io::Read::read_to_end(&mut flate2::read::MultiGzDecoder::new(&d[..]), &mut out)
                    .expect("gzip");
                out
            })
            .collect()
    } else {
        data
    };
    let bytes: usize = data.iter().map(Vec::len).sum();
    let (t_count, lines) = best(|| data.iter().map(|d| memchr::memchr_iter(b'\n', d).count()).sum::<usize>());
    // every field of every line after the header, as (start, end) offsets
    let split = |d: &[u8]| -> Vec<(u32, u32)> {
        let body = memchr::memchr(b'\n', d).map_or(0, |i| i + 1);
        let mut out = Vec::with_capacity(d.len() / 8);
        let mut start = body;
        for i in memchr::memchr2_iter(b',', b'\n', &d[body..]) {
            let end = body + i;
            out.push((start as u32, end as u32));
            start = end + 1;
        }
        out
    };
    let (t_split, fields) = best(|| data.iter().map(|d| split(d)).collect::<Vec<_>>());
    let n: usize = fields.iter().map(Vec::len).sum();
    let sum_with = |p: &dyn Fn(&[u8]) -> f64| -> f64 {
        let mut s = 0.0;
        for (d, f) in data.iter().zip(&fields) {
            for &(a, b) in f {
                s += p(&d[a as usize..b as usize]);
            }
        }
        s
    };
    let (t_ff, s_ff) = best(|| sum_with(&|x| fast_float2::parse::<f64, _>(x).unwrap_or(f64::NAN)));
    let (t_own, s_own) = best(|| sum_with(&|x| frfkit::io::csv::parse_number(x).unwrap_or(f64::NAN)));
    assert_eq!(s_ff.to_bits(), s_own.to_bits(), "both parsers give the same doubles");
    // split and parse in one scan, as frfkit's rows do: each number parsed where it starts,
    // its end found by the parser, the next byte checked for the separator or line end
    let fused = |d: &[u8]| -> f64 {
        let mut i = memchr::memchr(b'\n', d).map_or(d.len(), |i| i + 1);
        let mut s = 0.0;
        while i < d.len() {
            let (v, n) = fast_float2::parse_partial::<f64, _>(&d[i..]).expect("a number");
            s += v;
            i += n;
            assert!(matches!(d.get(i), Some(b',' | b'\n') | None), "a separator after the number");
            i += 1;
        }
        s
    };
    let (t_fused, s_fused) = best(|| data.iter().map(|d| fused(d)).sum::<f64>());
    let s_split: f64 = {
        let mut s = 0.0;
        for (d, f) in data.iter().zip(&fields) {
            s += f
                .iter()
                .map(|&(a, b)| fast_float2::parse::<f64, _>(&d[a as usize..b as usize]).unwrap_or(f64::NAN))
                .sum::<f64>();
        }
        s
    };
    assert!(s_fused.is_finite() && s_split.is_finite(), "every field a number");
    let mb = bytes as f64 / 1e6;
    println!("{} files, {mb:.1} MB, {lines} lines, {n} fields", files.len());
    let row = |name: &str, t: f64| println!("{name:<40} {t:>7.3} s CPU  {:>7.0} MB/s", mb / t);
    if gz {
        row("inflate (flate2 + zlib-rs)", t_inflate);
    }
    row("count lines (memchr)", t_count);
    row("SHA-256", t_sha);
    row("split fields (memchr2)", t_split);
    row("parse fields: fast-float2", t_ff);
    row("parse fields: frfkit parse_number", t_own);
    row("split + parse in one scan: fast-float2", t_fused);
    let floor = t_inflate + t_sha + t_fused.min(t_split + t_ff.min(t_own));
    println!(
        "floor, (inflate +) hash + the fastest split and parse: {floor:.3} s CPU; on 2 cores at best {:.3} s wall",
        floor / 2.0
    );
}

fn mcap_floor(data: &[Vec<u8>]) {
    let bytes: usize = data.iter().map(Vec::len).sum();
    // the chunks' records, decompressed and CRC-checked: (messages, message bytes, chunks)
    let chunks = |d: &[u8]| -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        for r in mcap::read::LinearReader::new(d).expect("an MCAP file") {
            if let mcap::records::Record::Chunk { header, data } = r.expect("a readable record") {
                let raw = match header.compression.as_str() {
                    "zstd" => zstd::bulk::decompress(&data, header.uncompressed_size as usize).expect("zstd"),
                    "" => data.into_owned(),
                    other => panic!("compression {other} not timed here"),
                };
                assert_eq!(crc32fast::hash(&raw), header.uncompressed_crc, "chunk CRC");
                out.push(raw);
            }
        }
        out
    };
    let (t_chunks, decoded) = best(|| data.iter().map(|d| chunks(d)).collect::<Vec<_>>());
    // message records inside the chunks: opcode 0x05, body = channel u16, sequence u32,
    // log and publish time u64, then the message data
    let messages = |c: &[u8], on: &mut dyn FnMut(u64, &[u8])| {
        let mut at = 0;
        while at + 9 <= c.len() {
            let len = u64::from_le_bytes(c[at + 1..at + 9].try_into().expect("8 bytes")) as usize;
            let body = &c[at + 9..at + 9 + len];
            if c[at] == 0x05 {
                on(u64::from_le_bytes(body[6..14].try_into().expect("8 bytes")), &body[22..]);
            }
            at += 9 + len;
        }
    };
    let (t_frame, (n, message_bytes)) = best(|| {
        let (mut n, mut b, mut t) = (0usize, 0usize, 0u64);
        for c in decoded.iter().flatten() {
            messages(c, &mut |time, m| {
                n += 1;
                b += m.len();
                t ^= time;
            });
        }
        std::hint::black_box(t);
        (n, b)
    });
    let (t_sha, _) = best(|| data.iter().map(|d| sha2::Sha256::digest(d)[0]).fold(0u8, |a, b| a ^ b));
    let (t_scan, numbers) = best(|| {
        let (mut s, mut k) = (0.0, 0usize);
        for c in decoded.iter().flatten() {
            messages(c, &mut |_, m| {
                for i in memchr::memchr_iter(b':', m) {
                    let rest = &m[i + 1..];
                    let end = memchr::memchr2(b',', b'}', rest).unwrap_or(rest.len());
                    if let Ok(v) = fast_float2::parse::<f64, _>(rest[..end].trim_ascii()) {
                        s += v;
                        k += 1;
                    }
                }
            });
        }
        std::hint::black_box(s);
        k
    });
    let mb = bytes as f64 / 1e6;
    println!(
        "{} files, {mb:.1} MB, {n} messages ({:.1} MB of message data), {numbers} numbers",
        data.len(),
        message_bytes as f64 / 1e6
    );
    let row = |name: &str, t: f64| println!("{name:<40} {t:>7.3} s CPU  {:>7.0} MB/s", mb / t);
    row("chunks: zstd + CRC-32", t_chunks);
    row("message records (framing)", t_frame);
    row("SHA-256", t_sha);
    row("scan + parse numbers: fast-float2", t_scan);
    let floor = t_chunks + t_frame + t_sha + t_scan;
    println!("all of these: {floor:.3} s CPU; on 2 cores at best {:.3} s wall", floor / 2.0);
}
