//! MCAP experiment logs ([mcap.dev](https://mcap.dev/spec)) behind the same
//! [`ExperimentSource`] interface as CSV.
//!
//! Channels must use the `json` message encoding. Every numeric leaf of a message becomes a
//! column named `topic.field` (nested objects add `.sub`; strings, booleans and arrays are
//! ignored), e.g. `rig.u` or `sensors.y.value`. Samples are timed by the message log time (ns).
//! Each channel must be uniformly sampled — every step within ±1 % of the channel's median
//! step, else the error says whether a sample was dropped (a step ≥ 1.5×), duplicated (≤ 0.5×)
//! or the timing is irregular — and all channels must share the sample period (1e-6 relative),
//! the number of samples and the start time within 1 % of a period: then row `k` holds every
//! channel's `k`-th message. Chunked files with zstd or lz4 compression are read (by the `mcap`
//! crate's linear reader, which also reads files without a summary); a truncated or corrupt file
//! is refused naming the last good message.

use super::experiment::{ExperimentSource, Timing};
use crate::error::{Error, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// An MCAP file read into columns.
pub struct McapSource {
    path: PathBuf,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    fs_hz: f64,
    t0: f64,
    sha256: String,
}

/// One channel's samples while reading.
struct Channel {
    topic: String,
    fields: Vec<String>,
    times: Vec<u64>,
    values: Vec<Vec<f64>>,
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Number(n) => out.push((prefix.to_string(), n.as_f64().unwrap_or(f64::NAN))),
        Value::Object(m) => {
            for (k, x) in m {
                flatten(&format!("{prefix}.{k}"), x, out);
            }
        }
        _ => {}
    }
}

impl McapSource {
    /// Read and check `path` (module doc).
    pub fn open(path: &Path) -> Result<McapSource> {
        let bytes = super::read_bytes(path)?;
        let sha256 = super::sha256_hex(&bytes);
        let p = path.display();
        let stream = mcap::MessageStream::new(&bytes)
            .map_err(|e| Error::data(format!("{p}: not an MCAP file: {e}")))?;
        let mut channels: Vec<(u16, Channel)> = Vec::new();
        let (mut count, mut last_time) = (0usize, None::<u64>);
        for m in stream {
            let m = m.map_err(|e| {
                let last = last_time.map_or("none".to_string(), |t| format!("log time {t} ns"));
                Error::data(format!(
                    "{p}: truncated or corrupt MCAP after {count} good message(s) (last: {last}): {e}"
                ))
            })?;
            count += 1;
            last_time = Some(m.log_time);
            let ch = &m.channel;
            if ch.message_encoding != "json" {
                return Err(Error::data(format!(
                    "{p}: channel '{}' has message encoding '{}'; frfkit reads json channels",
                    ch.topic, ch.message_encoding
                )));
            }
            let v: Value = serde_json::from_slice(&m.data).map_err(|e| {
                Error::data(format!("{p}: channel '{}', message {count}: invalid JSON: {e}", ch.topic))
            })?;
            let mut leaves = Vec::new();
            flatten(&ch.topic, &v, &mut leaves);
            let k = match channels.iter().position(|(id, _)| *id == ch.id) {
                Some(k) => k,
                None => {
                    channels.push((
                        ch.id,
                        Channel {
                            topic: ch.topic.clone(),
                            fields: leaves.iter().map(|(n, _)| n.clone()).collect(),
                            times: Vec::new(),
                            values: vec![Vec::new(); leaves.len()],
                        },
                    ));
                    channels.len() - 1
                }
            };
            let c = &mut channels[k].1;
            for (f, col) in c.fields.iter().zip(c.values.iter_mut()) {
                let x = leaves.iter().find(|(n, _)| n == f).map(|(_, x)| *x).ok_or_else(|| {
                    Error::data(format!(
                        "{p}: channel '{}', message {}: no field '{f}'",
                        c.topic,
                        c.times.len() + 1
                    ))
                })?;
                if !x.is_finite() {
                    return Err(Error::data(format!(
                        "{p}: column '{f}', row {}: {x} is not a finite number",
                        c.times.len() + 1
                    )));
                }
                col.push(x);
            }
            c.times.push(m.log_time);
        }
        let channels: Vec<Channel> =
            channels.into_iter().map(|(_, c)| c).filter(|c| !c.fields.is_empty()).collect();
        let Some(first) = channels.first() else {
            return Err(Error::data(format!("{p}: no channel with numeric fields")));
        };
        let period = |c: &Channel| -> Result<f64> {
            if c.times.len() < 2 {
                return Err(Error::data(format!("{p}: channel '{}' has fewer than two messages", c.topic)));
            }
            let mut d: Vec<i128> = c.times.windows(2).map(|w| w[1] as i128 - w[0] as i128).collect();
            let mut sorted = d.clone();
            sorted.sort_unstable();
            let med = sorted[sorted.len() / 2] as f64;
            if med <= 0.0 {
                return Err(Error::data(format!("{p}: channel '{}': log times do not increase", c.topic)));
            }
            for (k, dk) in d.drain(..).enumerate() {
                let r = dk as f64 / med;
                if (r - 1.0).abs() > 0.01 {
                    let t = c.times[k] as f64 * 1e-9;
                    let what = if r >= 1.5 {
                        format!("{} sample(s) dropped", (r - 1.0).round())
                    } else if r <= 0.5 {
                        "a duplicated sample".to_string()
                    } else {
                        format!("non-uniform timing (step {:.4} of the median {:.6} s)", r, med * 1e-9)
                    };
                    return Err(Error::data(format!(
                        "{p}: channel '{}', after message {} (t = {t} s): {what}",
                        c.topic,
                        k + 1
                    )));
                }
            }
            Ok((c.times[c.times.len() - 1] - c.times[0]) as f64 / (c.times.len() - 1) as f64)
        };
        let dt = period(first)?;
        for c in &channels[1..] {
            let d = period(c)?;
            if ((d - dt) / dt).abs() > 1e-6 || c.times.len() != first.times.len() {
                return Err(Error::data(format!(
                    "{p}: channel '{}' ({} samples every {} s) does not share the clock of '{}' ({} samples every {} s)",
                    c.topic,
                    c.times.len(),
                    d * 1e-9,
                    first.topic,
                    first.times.len(),
                    dt * 1e-9
                )));
            }
            let off = (c.times[0] as f64 - first.times[0] as f64).abs();
            if off > 0.01 * dt {
                return Err(Error::data(format!(
                    "{p}: channel '{}' starts {} s after '{}': not aligned within 1 % of the sample period",
                    c.topic,
                    off * 1e-9,
                    first.topic
                )));
            }
        }
        let t0 = first.times[0] as f64 * 1e-9;
        let (mut names, mut columns) = (Vec::new(), Vec::new());
        for c in channels {
            names.extend(c.fields);
            columns.extend(c.values);
        }
        Ok(McapSource { path: path.to_path_buf(), names, columns, fs_hz: 1e9 / dt, t0, sha256 })
    }
}

impl ExperimentSource for McapSource {
    fn path(&self) -> &Path {
        &self.path
    }
    fn names(&self) -> &[String] {
        &self.names
    }
    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing> {
        if let Some(f) = fs_hz
            && ((f - self.fs_hz) / f).abs() > 1e-6
        {
            return Err(Error::data(format!(
                "{}: sampled at {} Hz (log times), not {f} Hz",
                self.path.display(),
                self.fs_hz
            )));
        }
        let rows = self.columns.first().map_or(0, Vec::len);
        let mut row = vec![0.0; columns.len()];
        for k in 0..rows {
            for (r, &c) in row.iter_mut().zip(columns) {
                *r = self.columns[c][k];
            }
            sink(&row)?;
        }
        Ok(Timing { rows, fs_hz: self.fs_hz, t0: self.t0 })
    }
    fn count_rows(&mut self, _fs_hz: Option<f64>) -> Result<usize> {
        Ok(self.columns.first().map_or(0, Vec::len))
    }
    fn sha256_hex(&mut self) -> Result<String> {
        Ok(self.sha256.clone())
    }
}
