//! The records of a data group: fixed-length rows of a channel group, read through data lists
//! and (deflate, transposed) zipped blocks, each row's values decoded by its channels.

use super::*;

/// The records of one channel group, read in order from its data group's fragments.
pub(super) struct Records<'a> {
    pub(super) file: &'a str,
    pub(super) g: &'a Group,
    pub(super) f: BufReader<File>,
    /// The fragment being read, and the bytes left in it (plain) or its inflated bytes.
    pub(super) next: usize,
    pub(super) plain_left: u64,
    pub(super) inflated: Vec<u8>,
    pub(super) at: usize,
    /// Record bytes read so far (for messages).
    pub(super) records: u64,
}

impl<'a> Records<'a> {
    pub(super) fn new(file: &'a str, path: &Path, g: &'a Group) -> Result<Records<'a>> {
        let f = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
        Ok(Records {
            file,
            g,
            f: BufReader::with_capacity(1 << 20, f),
            next: 0,
            plain_left: 0,
            inflated: Vec::new(),
            at: 0,
            records: 0,
        })
    }

    pub(super) fn error(&self, why: String) -> Error {
        Error::data(format!(
            "{}: channel group '{}', record {}: {why}",
            self.file,
            self.g.label,
            self.records + 1
        ))
    }

    /// Fill `out` from the data; `false` at the end of the data (before any byte of `out`).
    pub(super) fn fill(&mut self, out: &mut [u8]) -> Result<bool> {
        let mut done = 0;
        while done < out.len() {
            if self.plain_left > 0 {
                let n = (out.len() - done).min(usize::try_from(self.plain_left).unwrap_or(usize::MAX));
                self.f
                    .read_exact(&mut out[done..done + n])
                    .map_err(|e| self.error(format!("the data cannot be read: {e}")))?;
                self.plain_left -= n as u64;
                done += n;
                continue;
            }
            if self.at < self.inflated.len() {
                let n = (out.len() - done).min(self.inflated.len() - self.at);
                out[done..done + n].copy_from_slice(&self.inflated[self.at..self.at + n]);
                self.at += n;
                done += n;
                continue;
            }
            let Some(&frag) = self.g.fragments.get(self.next) else {
                if done == 0 {
                    return Ok(false);
                }
                return Err(self.error("the data end inside a record (truncated)".into()));
            };
            self.next += 1;
            match frag {
                Fragment::Plain { offset, len } => {
                    self.f.seek(SeekFrom::Start(offset)).map_err(|e| self.error(format!("seek: {e}")))?;
                    self.plain_left = len;
                }
                Fragment::Zipped { offset, len, transposed, inflated } => {
                    self.f.seek(SeekFrom::Start(offset)).map_err(|e| self.error(format!("seek: {e}")))?;
                    let mut z = flate2::read::ZlibDecoder::new((&mut self.f).take(len));
                    let mut buf = Vec::with_capacity(inflated as usize);
                    (&mut z).take(inflated + 1).read_to_end(&mut buf).map_err(|e| {
                        self.error(format!("the ##DZ block at byte {} does not inflate: {e}", offset - 48))
                    })?;
                    if buf.len() as u64 != inflated {
                        return Err(self.error(format!(
                            "the ##DZ block at byte {} inflates to {} bytes, not the {inflated} it states",
                            offset - 48,
                            buf.len()
                        )));
                    }
                    if let Some(cols) = transposed {
                        buf = untranspose(&buf, cols as usize);
                    }
                    self.inflated = buf;
                    self.at = 0;
                }
            }
        }
        Ok(true)
    }

    /// The next record of the group into `record` (its data and invalidation bytes), skipping
    /// the records of the other groups of an unsorted data group; `false` at the end.
    pub(super) fn next_record(&mut self, record: &mut [u8]) -> Result<bool> {
        let g = self.g;
        if g.id_bytes == 0 {
            let more = self.fill(record)?;
            self.records += u64::from(more);
            return Ok(more);
        }
        let mut id = [0u8; 8];
        let mut skip = Vec::new();
        loop {
            if !self.fill(&mut id[..g.id_bytes as usize])? {
                return Ok(false);
            }
            let rid = u64::from_le_bytes(id);
            if rid == g.record_id {
                if !self.fill(record)? {
                    return Err(self.error("the data end inside a record (truncated)".into()));
                }
                self.records += 1;
                return Ok(true);
            }
            let size = match g.others.iter().find(|(r, _)| *r == rid) {
                Some((_, Some(n))) => *n,
                Some((_, None)) => {
                    let mut len = [0u8; 4];
                    if !self.fill(&mut len)? {
                        return Err(self.error("the data end inside a record (truncated)".into()));
                    }
                    u32::from_le_bytes(len) as usize
                }
                None => {
                    return Err(self.error(format!(
                        "a record of id {rid}, which no channel group of the data group has"
                    )));
                }
            };
            // skipped in pieces: a length read from the file is not allocated at once
            let mut left = size;
            while left > 0 {
                let n = left.min(1 << 16);
                skip.resize(n, 0);
                if !self.fill(&mut skip)? {
                    return Err(self.error("the data end inside a record (truncated)".into()));
                }
                left -= n;
            }
        }
    }
}

/// Bytes stored transposed in rows of `cols` (`dz_zip_type` 1) back in record order: the first
/// `rows·cols` bytes were written column by column, the rest as they are.
pub fn untranspose(b: &[u8], cols: usize) -> Vec<u8> {
    let rows = b.len() / cols;
    let mut out = vec![0u8; b.len()];
    for c in 0..cols {
        for r in 0..rows {
            out[r * cols + c] = b[c * rows + r];
        }
    }
    out[rows * cols..].copy_from_slice(&b[rows * cols..]);
    out
}
