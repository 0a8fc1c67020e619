//! Discrete Fourier transforms with the thesis' scaling.
//!
//! `U(k) = 1/√N · Σ_{n=0}^{N-1} u(n) e^{-j2πnk/N}` — eq. (3.1); inverse eq. (3.2) with the
//! same `1/√N`. The fast transforms use `realfft` (RustFFT underneath); [`dft_naive`] is the
//! slow, obviously-correct oracle the tests compare them against (RustFFT keeps one too).

use crate::C64;
use realfft::RealFftPlanner;

/// One-sided DFT of a real sequence, bins `0..=N/2`, scaled by `1/√N` (eq. 3.1).
///
/// # Panics
/// Never: the buffers come from the FFT planner.
pub fn dft(x: &[f64]) -> Vec<C64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut input = x.to_vec();
    let mut out = fft.make_output_vec();
    fft.process(&mut input, &mut out).expect("buffer sizes come from the planner");
    let scale = 1.0 / (n as f64).sqrt();
    out.iter_mut().for_each(|v| *v *= scale);
    out
}

/// DFT of `x` at selected bins only, eq. (3.1): cheaper than [`dft`] when few bins are
/// needed from a long record (O(N·bins)). Phase is reduced exactly as `(n·k) mod N`.
pub fn dft_bins(x: &[f64], bins: &[usize]) -> Vec<C64> {
    let n = x.len();
    let scale = 1.0 / (n as f64).sqrt();
    bins.iter()
        .map(|&k| {
            let mut acc = C64::new(0.0, 0.0);
            let mut idx = 0usize; // (n·k) mod N, updated incrementally
            let step = k % n.max(1);
            for &v in x {
                let ang = -std::f64::consts::TAU * idx as f64 / n as f64;
                acc += C64::from_polar(v, ang);
                idx += step;
                if idx >= n {
                    idx -= n;
                }
            }
            acc * scale
        })
        .collect()
}

/// Slow reference DFT, all bins `0..N`, eq. (3.1) summed term by term.
pub fn dft_naive(x: &[f64]) -> Vec<C64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let s: C64 = x
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let ang = -std::f64::consts::TAU * ((i * k) % n) as f64 / n as f64;
                    C64::from_polar(v, ang)
                })
                .sum();
            s / (n as f64).sqrt()
        })
        .collect()
}

/// Inverse of [`dft`]: real sequence of length `n` from the one-sided spectrum
/// (`n/2 + 1` bins), eq. (3.2). Imaginary parts of the DC and Nyquist bins are ignored.
///
/// # Panics
/// If `spectrum` holds fewer than `n/2 + 1` bins.
pub fn idft(spectrum: &[C64], n: usize) -> Vec<f64> {
    assert_eq!(spectrum.len(), n / 2 + 1, "one-sided spectrum length");
    let mut planner = RealFftPlanner::<f64>::new();
    let ifft = planner.plan_fft_inverse(n);
    let mut input = spectrum.to_vec();
    input[0].im = 0.0;
    if n.is_multiple_of(2) {
        input[n / 2].im = 0.0;
    }
    let mut out = ifft.make_output_vec();
    ifft.process(&mut input, &mut out).expect("buffer sizes come from the planner");
    let scale = 1.0 / (n as f64).sqrt();
    out.iter_mut().for_each(|v| *v *= scale);
    out
}

/// Repeated DFTs (eq. 3.1) of periods of `N` samples at fixed bins, reusing one FFT plan and
/// its buffers — the inner loop of periodic FRF estimation.
pub struct PeriodDft {
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    input: Vec<f64>,
    output: Vec<C64>,
    scratch: Vec<C64>,
    bins: Vec<usize>,
    scale: f64,
}

impl PeriodDft {
    /// Plan for periods of `n` samples and the bins `bins` (each `< n/2 + 1`).
    ///
    /// # Panics
    /// If a bin lies above `n/2`.
    pub fn new(n: usize, bins: &[usize]) -> Self {
        assert!(bins.iter().all(|&k| k <= n / 2), "bins within the one-sided spectrum");
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        PeriodDft {
            input: fft.make_input_vec(),
            output: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
            bins: bins.to_vec(),
            scale: 1.0 / (n as f64).sqrt(),
        }
    }

    /// Append the DFT of one period `x` at the bins to `out`.
    ///
    /// # Panics
    /// If `x` is not `n` samples long.
    pub fn transform(&mut self, x: &[f64], out: &mut Vec<C64>) {
        self.input.copy_from_slice(x);
        self.fft
            .process_with_scratch(&mut self.input, &mut self.output, &mut self.scratch)
            .expect("buffer sizes come from the planner");
        out.extend(self.bins.iter().map(|&k| self.output[k] * self.scale));
    }
}

/// What is removed from each segment before it is windowed (as `scipy.signal.csd`'s `detrend`):
/// a constant operating point or a drift would otherwise leak through the window into the
/// lowest bins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Detrend {
    /// Nothing.
    #[default]
    None,
    /// The segment's mean.
    Mean,
    /// The segment's least-squares straight line.
    Linear,
}

impl Detrend {
    /// Remove the trend from `x` in place.
    pub fn apply(self, x: &mut [f64]) {
        let l = x.len();
        if l == 0 || self == Detrend::None {
            return;
        }
        let mean = x.iter().sum::<f64>() / l as f64;
        let slope = if self == Detrend::Linear && l > 1 {
            // centred abscissa t = n − (l − 1)/2: the slope decouples from the mean
            let c = (l - 1) as f64 / 2.0;
            let (num, den) = x.iter().enumerate().fold((0.0, 0.0), |(a, b), (n, &v)| {
                let t = n as f64 - c;
                (a + t * v, b + t * t)
            });
            num / den
        } else {
            0.0
        };
        let c = (l - 1) as f64 / 2.0;
        for (n, v) in x.iter_mut().enumerate() {
            *v -= mean + slope * (n as f64 - c);
        }
    }
}

/// Spectral windows of §3.3.2, in their periodic (DFT-even) form `w(n)`, `n = 0..L−1`, as
/// used for spectral estimation (Harris 1978, "On the use of windows for harmonic analysis
/// with the discrete Fourier transform", Proc. IEEE 66(1)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// `w = 1` (eq. 3.11).
    Rectangular,
    /// `0.5 − 0.5 cos(2πn/L)`.
    Hann,
    /// `0.54 − 0.46 cos(2πn/L)`.
    Hamming,
    /// `0.42 − 0.5 cos(2πn/L) + 0.08 cos(4πn/L)`.
    Blackman,
    /// Triangle `1 − |2n/L − 1|`.
    Bartlett,
    /// Tukey (tapered cosine) with taper fraction `α ∈ [0, 1]`: flat in the middle, Hann
    /// tapers over `αL/2` samples at each end (α = 0 rectangular, α = 1 Hann).
    Tukey(f64),
}

impl Window {
    /// Parse `rect`, `hann`, `hamming`, `blackman`, `bartlett` or `tukey:α`.
    ///
    /// # Errors
    /// An unknown window name, or a Tukey taper outside [0, 1].
    pub fn parse(text: &str) -> crate::Result<Window> {
        Ok(match text {
            "rect" | "rectangular" => Window::Rectangular,
            "hann" | "hanning" => Window::Hann,
            "hamming" => Window::Hamming,
            "blackman" => Window::Blackman,
            "bartlett" => Window::Bartlett,
            _ => match text.strip_prefix("tukey:").map(|a| a.parse::<f64>()) {
                Some(Ok(a)) if (0.0..=1.0).contains(&a) => Window::Tukey(a),
                _ => {
                    return Err(crate::Error::usage(format!(
                        "unknown window '{text}' (rect, hann, hamming, blackman, bartlett, tukey:α with 0 ≤ α ≤ 1)"
                    )));
                }
            },
        })
    }

    /// The name [`Window::parse`] reads (`rect`, `hann`, …, `tukey:α`).
    pub fn name(&self) -> String {
        match self {
            Window::Rectangular => "rect".into(),
            Window::Hann => "hann".into(),
            Window::Hamming => "hamming".into(),
            Window::Blackman => "blackman".into(),
            Window::Bartlett => "bartlett".into(),
            Window::Tukey(a) => format!("tukey:{a}"),
        }
    }

    /// The `l` window samples.
    pub fn samples(&self, l: usize) -> Vec<f64> {
        use std::f64::consts::TAU;
        let lf = l as f64;
        (0..l)
            .map(|n| {
                let x = n as f64 / lf;
                match *self {
                    Window::Rectangular => 1.0,
                    Window::Hann => 0.5 - 0.5 * (TAU * x).cos(),
                    Window::Hamming => 0.54 - 0.46 * (TAU * x).cos(),
                    Window::Blackman => 0.42 - 0.5 * (TAU * x).cos() + 0.08 * (2.0 * TAU * x).cos(),
                    Window::Bartlett => 1.0 - (2.0 * x - 1.0).abs(),
                    Window::Tukey(a) => {
                        let edge = a / 2.0;
                        if a == 0.0 || (edge..=1.0 - edge).contains(&x) {
                            1.0
                        } else if x < edge {
                            0.5 - 0.5 * (std::f64::consts::PI * x / edge).cos()
                        } else {
                            0.5 - 0.5 * (std::f64::consts::PI * (1.0 - x) / edge).cos()
                        }
                    }
                }
            })
            .collect()
    }
}
