//! `design-signal` as library calls: the period from the user's terms ([`period_samples`]),
//! an amplitude profile from a table file ([`Profile::read_table`]), and for a designed
//! [`Signal`] its summary ([`Signal::notes`]) and its figure ([`Signal::figure`]). The design
//! itself is [`super::design`].

use super::lines::show;
use super::profile::Profile;
use super::{Excitation, Signal};
use crate::error::{Error, Result};
use crate::io::experiment::read_table;
use crate::stage::Notes;
use std::path::Path;

/// A period as the user gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Period {
    /// `N` samples.
    Samples(usize),
    /// Seconds; `N = T·fs` must be a whole number.
    Seconds(f64),
}

/// Samples per period from `period` at `fs_hz`; without one, a PRBS takes a whole sequence
/// (`clock_samples·(2^order − 1)`).
///
/// # Errors
/// A period of seconds that is not a whole number of samples, a PRBS order outside 2..=24, no
/// period for another kind.
pub fn period_samples(period: Option<Period>, fs_hz: f64, excitation: &Excitation) -> Result<usize> {
    match period {
        Some(Period::Samples(n)) => Ok(n),
        Some(Period::Seconds(t)) => {
            let n = t * fs_hz;
            if !(n.is_finite() && n >= 1.0) || (n - n.round()).abs() > 1e-9 * n.max(1.0) {
                return Err(Error::usage(format!(
                    "a period of {t} s at {} Hz gives {n} samples, not a whole number",
                    show(fs_hz)
                ))
                .with_field("period_s"));
            }
            Ok(n.round() as usize)
        }
        None => match excitation {
            Excitation::Prbs { order, clock_samples, .. } if *order <= 24 => {
                Ok(clock_samples * ((1usize << order) - 1))
            }
            Excitation::Prbs { order, .. } => {
                Err(Error::usage(format!("PRBS order must lie in 2..=24, not {order}")).with_field("order"))
            }
            _ => Err(Error::usage("the period is needed (samples or seconds)").with_field("period_samples")),
        },
    }
}

impl Profile {
    /// An amplitude profile from a CSV table with columns `freq_hz` (increasing) and `amplitude`
    /// (positive), linearly interpolated.
    ///
    /// # Errors
    /// A file that cannot be read, a missing column, or a row out of order or non-positive,
    /// named by file, line and column.
    pub fn read_table(path: &Path) -> Result<Profile> {
        let table = read_table(path)?;
        let f = table.column("freq_hz")?;
        let amp = table.column("amplitude")?;
        if let Some(i) = (1..f.len()).find(|&i| f[i] <= f[i - 1]) {
            return Err(Error::data(format!(
                "{}: line {}, column 'freq_hz': frequencies must increase",
                path.display(),
                i + 2
            )));
        }
        if let Some(i) = amp.iter().position(|&v| v <= 0.0) {
            return Err(Error::data(format!(
                "{}: line {}, column 'amplitude': amplitudes must be positive",
                path.display(),
                i + 2
            )));
        }
        Ok(Profile::Table(f.iter().copied().zip(amp.iter().copied()).collect()))
    }
}

impl Signal {
    /// The summary: kind, sample rate, period, lines, experiments; every channel's metrics and
    /// crest-factor minimisation; then the warnings.
    ///
    /// # Panics
    /// Never for a designed signal: it has at least one line.
    pub fn notes(&self) -> Notes {
        let mut n = Notes::new();
        let g = self.grid();
        n.info(format!(
            "{}: fs = {} Hz, N = {} samples ({} s), {} period(s), {} line(s) from {} to {} Hz, {} experiment(s)",
            self.spec.excitation.kind_name(),
            show(g.fs_hz),
            g.samples_per_period,
            show(g.samples_per_period as f64 / g.fs_hz),
            self.spec.periods,
            self.harmonics.len(),
            show(g.freq_hz(self.harmonics[0])),
            show(g.freq_hz(*self.harmonics.last().expect("at least one line"))),
            self.n_experiments()
        ));
        if !self.detection.is_empty() {
            n.info(format!("detection lines (unexcited): {}", self.detection.len()));
        }
        for c in &self.channels {
            let m = &c.metrics;
            n.info(format!(
                "{}: peak {:.4}, rms {:.4}, crest factor {:.3} (in-band Cr, eq. 3.24: {:.3}), time factor {:.3}, in-band power {:.2} %",
                c.name,
                m.peak,
                m.rms,
                m.crest_factor,
                m.crest_factor_effective,
                m.time_factor,
                100.0 * m.power_ratio
            ));
            if let Some(r) = c.crest {
                n.info(format!(
                    "{}: crest-factor minimisation: {:.3} -> {:.3} in {} iterations",
                    c.name, r.before, r.after, r.iterations
                ));
            }
        }
        for w in &self.warnings {
            n.warn(w.clone());
        }
        n
    }

    /// The headline numbers (docs/cli.md, `design-signal`): `samples_per_period`, `periods`,
    /// `lines` (listed), `detection_lines`, `experiments`, `f_min_hz`/`f_max_hz`, the direction
    /// matrix's condition number (`directions_condition`, when finite), and per channel its
    /// `peak`, `rms`, `crest_factor` and in-band `crest_factor_effective` (eq. 3.24).
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        let g = self.grid();
        v.insert("samples_per_period".into(), g.samples_per_period.into());
        v.insert("periods".into(), self.spec.periods.into());
        v.insert("lines".into(), self.harmonics.len().into());
        v.insert("detection_lines".into(), self.detection.len().into());
        v.insert("experiments".into(), self.n_experiments().into());
        if let (Some(&lo), Some(&hi)) = (self.harmonics.first(), self.harmonics.last()) {
            v.insert("f_min_hz".into(), g.freq_hz(lo).into());
            v.insert("f_max_hz".into(), g.freq_hz(hi).into());
        }
        if self.directions_condition.is_finite() {
            v.insert("directions_condition".into(), self.directions_condition.into());
        }
        for c in &self.channels {
            let m = &c.metrics;
            for (k, x) in [
                ("peak", m.peak),
                ("rms", m.rms),
                ("crest_factor", m.crest_factor),
                ("crest_factor_effective", m.crest_factor_effective),
            ] {
                v.insert(format!("{}.{k}", c.name), x.into());
            }
        }
        v
    }

    /// One period of every distinct base waveform and its amplitude spectrum (direction
    /// designs share one waveform: it is drawn once, as the base signal).
    ///
    /// # Errors
    /// When the plot cannot be drawn.
    pub fn figure(&self) -> Result<String> {
        super::figures::signal(self)
    }
}
