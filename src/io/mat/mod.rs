//! MATLAB MAT-files, level 5 (what MATLAB's `save -v7` writes without compression and
//! `load` / `scipy.io.loadmat` read): the FRF export, and experiments read from MAT-files
//! ([`MatSource`], in `read`).
//!
//! The format (MathWorks, "MAT-File Format", level 5): a 128-byte header — 116 bytes of text,
//! 8 bytes of subsystem offset, the version `0x0100` and the endian mark `IM` (little
//! endian here) — then one `miMATRIX` data element per variable. An element is a tag (`u32`
//! type, `u32` byte count) and its data padded to 8 bytes; data of at most 4 bytes go in the
//! "small data element" form (type and count in one `u32`, the data in the tag's second half).
//! A matrix holds its array flags (class, and `0x0800` for complex), its dimensions (`i32`), its
//! name, then the real part and, if complex, the imaginary part, column-major. Character data
//! are `miUTF8`; a cell array holds one unnamed matrix per cell. The choices where the format
//! leaves some (element forms, padding, a cell of names as a column) are those of
//! `scipy.io.savemat(..., do_compression=False, oned_as="column")`, and a test holds the bytes
//! after the header to that writer's output.

#[doc(hidden)]
pub mod read;

pub use read::MatSource;

use super::frf_file::FrfFile;
use super::model_file::StateSpaceFile;
use crate::error::{Error, Result};

#[doc(hidden)]
pub const MI_INT8: u32 = 1;
#[doc(hidden)]
pub const MI_INT32: u32 = 5;
#[doc(hidden)]
pub const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
#[doc(hidden)]
pub const MI_MATRIX: u32 = 14;
const MI_UTF8: u32 = 16;
const MX_CELL: u32 = 1;
const MX_CHAR: u32 = 4;
#[doc(hidden)]
pub const MX_DOUBLE: u32 = 6;
#[doc(hidden)]
pub const COMPLEX: u32 = 0x0800;

/// One data element: the small form for at most 4 bytes, else tag + data + padding.
#[doc(hidden)]
pub fn element(out: &mut Vec<u8>, kind: u32, data: &[u8]) {
    if data.len() <= 4 {
        out.extend_from_slice(&(kind | ((data.len() as u32) << 16)).to_le_bytes());
        out.extend_from_slice(data);
        out.resize(out.len() + 4 - data.len(), 0);
    } else {
        out.extend_from_slice(&kind.to_le_bytes());
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(data);
        out.resize(out.len().next_multiple_of(8), 0);
    }
}

/// A matrix element whose contents `body` writes after the flags, dimensions and name.
#[doc(hidden)]
pub fn matrix(
    out: &mut Vec<u8>,
    class: u32,
    flags: u32,
    dims: &[usize],
    var: &str,
    body: impl FnOnce(&mut Vec<u8>),
) {
    let mut m = Vec::new();
    element(&mut m, MI_UINT32, &[(class | flags).to_le_bytes(), 0u32.to_le_bytes()].concat());
    let d: Vec<u8> = dims.iter().flat_map(|&n| (n as i32).to_le_bytes()).collect();
    element(&mut m, MI_INT32, &d);
    element(&mut m, MI_INT8, var.as_bytes());
    body(&mut m);
    out.extend_from_slice(&MI_MATRIX.to_le_bytes());
    out.extend_from_slice(&(m.len() as u32).to_le_bytes());
    out.extend_from_slice(&m);
}

fn doubles(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(f64::to_le_bytes).collect()
}

/// A real (or, with `im`, complex) double array of `dims`, its values column-major.
fn double_array(out: &mut Vec<u8>, var: &str, dims: &[usize], re: &[f64], im: Option<&[f64]>) {
    let flags = if im.is_some() { COMPLEX } else { 0 };
    matrix(out, MX_DOUBLE, flags, dims, var, |m| {
        element(m, MI_DOUBLE, &doubles(re.iter().copied()));
        if let Some(im) = im {
            element(m, MI_DOUBLE, &doubles(im.iter().copied()));
        }
    });
}

/// A column cell array of character rows.
fn names(out: &mut Vec<u8>, var: &str, list: &[String]) {
    matrix(out, MX_CELL, 0, &[list.len(), 1], var, |m| {
        for s in list {
            matrix(m, MX_CHAR, 0, &[1, s.len()], "", |c| element(c, MI_UTF8, s.as_bytes()));
        }
    });
}

/// `[output][input][frequency]` nested arrays in MATLAB's column-major order of an
/// ny × nu × nf array (`o` fastest, then `i`, then `k`).
fn column_major(a: &[Vec<Vec<f64>>], ny: usize, nu: usize, nf: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(ny * nu * nf);
    for k in 0..nf {
        for i in 0..nu {
            for row in a.iter().take(ny) {
                out.push(row[i][k]);
            }
        }
    }
    out
}

/// The 128-byte header: text padded with blanks, no subsystem data, version 0x0100, `IM`.
#[doc(hidden)]
pub fn header(text: &str) -> Vec<u8> {
    let mut h = text.as_bytes()[..text.len().min(116)].to_vec();
    h.resize(116, b' ');
    h.extend_from_slice(&[0; 8]);
    h.extend_from_slice(&0x0100u16.to_le_bytes());
    h.extend_from_slice(b"IM");
    h
}

/// The FRF as a MAT-file: `response` (ny × nu × nf complex, as MATLAB's `frd` takes it),
/// `freq_hz` (nf × 1), `std` and `coherence` (ny × nu × nf, where present), and the names as
/// cell columns `inputs`, `outputs`. In MATLAB:
/// `load g.mat; G = frd(response, freq_hz, 'FrequencyUnit', 'Hz', 'InputName', inputs, 'OutputName', outputs)`.
/// The header names frfkit and no date, so the file is deterministic.
///
/// # Errors
/// Names that are not ASCII (MATLAB char data are UTF-16 in memory; kept to ASCII here), or
/// arrays of another shape than the names and frequencies give, or sizes beyond the format's
/// 32-bit counts.
pub fn write_frf_mat(f: &FrfFile) -> Result<Vec<u8>> {
    let (ny, nu, nf) = (f.outputs.len(), f.inputs.len(), f.freq_hz.len());
    check_ascii(f.inputs.iter().chain(&f.outputs))?;
    f.check_shape()?;
    // each matrix's byte count is a u32: 2 parts × 8 bytes × ny·nu·nf must fit
    if (ny * nu * nf).checked_mul(16).is_none_or(|b| b > u32::MAX as usize / 2) {
        return Err(Error::usage("the FRF is too large for a level-5 MAT-file (4 GiB per variable)"));
    }
    let mut out = header(&format!("MATLAB 5.0 MAT-file, written by frfkit {}", env!("CARGO_PKG_VERSION")));
    let dims = [ny, nu, nf];
    let (re, im) = (column_major(&f.re, ny, nu, nf), column_major(&f.im, ny, nu, nf));
    double_array(&mut out, "response", &dims, &re, Some(&im));
    double_array(&mut out, "freq_hz", &[nf, 1], &f.freq_hz, None);
    if let Some(s) = &f.std {
        double_array(&mut out, "std", &dims, &column_major(s, ny, nu, nf), None);
    }
    if let Some(c) = &f.coherence {
        double_array(&mut out, "coherence", &dims, &column_major(c, ny, nu, nf), None);
    }
    names(&mut out, "inputs", &f.inputs);
    names(&mut out, "outputs", &f.outputs);
    Ok(out)
}

/// A state-space model as a MAT-file: `A` (n × n), `B` (n × nu), `C` (ny × n), `D` (ny × nu),
/// `Ts` (the sample time in seconds; 0 for a continuous model, as MATLAB's `ss` takes it) and
/// the names as cell columns `inputs`, `outputs`. In MATLAB:
/// `load m.mat; sys = ss(A, B, C, D, Ts, 'InputName', inputs, 'OutputName', outputs)`.
/// Deterministic, as [`write_frf_mat`].
///
/// # Errors
/// Names that are not ASCII, matrices whose shapes do not agree with each other and the names,
/// or sizes beyond the format's 32-bit counts.
pub fn write_state_space_mat(
    ss: &StateSpaceFile,
    dt: Option<f64>,
    inputs: &[String],
    outputs: &[String],
) -> Result<Vec<u8>> {
    check_ascii(inputs.iter().chain(outputs))?;
    let (n, nu, ny) = (ss.a.len(), inputs.len(), outputs.len());
    let shaped =
        |m: &[Vec<f64>], rows: usize, cols: usize| m.len() == rows && m.iter().all(|r| r.len() == cols);
    if !(shaped(&ss.a, n, n) && shaped(&ss.b, n, nu) && shaped(&ss.c, ny, n) && shaped(&ss.d, ny, nu)) {
        return Err(Error::data(format!(
            "the state space must be A {n}×{n}, B {n}×{nu}, C {ny}×{n}, D {ny}×{nu} (states, inputs, outputs)"
        )));
    }
    if (n.max(nu).max(ny)).pow(2).checked_mul(8).is_none_or(|b| b > u32::MAX as usize / 2) {
        return Err(Error::usage("the model is too large for a level-5 MAT-file (4 GiB per variable)"));
    }
    let mut out = header(&format!("MATLAB 5.0 MAT-file, written by frfkit {}", env!("CARGO_PKG_VERSION")));
    for (var, m, rows, cols) in
        [("A", &ss.a, n, n), ("B", &ss.b, n, nu), ("C", &ss.c, ny, n), ("D", &ss.d, ny, nu)]
    {
        let values: Vec<f64> = (0..cols).flat_map(|j| m.iter().map(move |r| r[j])).collect();
        debug_assert_eq!(values.len(), rows * cols);
        double_array(&mut out, var, &[rows, cols], &values, None);
    }
    double_array(&mut out, "Ts", &[1, 1], &[dt.unwrap_or(0.0)], None);
    names(&mut out, "inputs", inputs);
    names(&mut out, "outputs", outputs);
    Ok(out)
}

/// Names must be ASCII (MATLAB char data are UTF-16 in memory; kept to ASCII here).
fn check_ascii<'a>(mut names: impl Iterator<Item = &'a String>) -> Result<()> {
    match names.find(|n| !n.is_ascii()) {
        Some(n) => {
            Err(Error::usage(format!("name '{n}' is not ASCII: a .mat export takes ASCII names; rename it")))
        }
        None => Ok(()),
    }
}
