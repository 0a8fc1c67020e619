//! A designed [`Signal`] in its interchange format `frfkit/signal@1`
//! ([`crate::io::signal_file`]).

use super::lines::LineSet;
use super::{Excitation, Layout, Phases, Signal};
use crate::io::signal_file::{
    ChannelFile, DesignParams, DetectionList, ExperimentRef, LineList, LineSetName, Parity, PhaseRule,
    SignalFile, SignalKind,
};

impl Excitation {
    /// The kind in file form.
    pub fn kind(&self) -> SignalKind {
        match self {
            Excitation::Multisine { .. } => SignalKind::Multisine,
            Excitation::SweptSine { .. } => SignalKind::SweptSine,
            Excitation::Prbs { .. } => SignalKind::Prbs,
            Excitation::Prms { .. } => SignalKind::Prms,
        }
    }
}

impl Signal {
    /// The file form of the design; `profile` is the amplitude profile as the user gave it,
    /// `files` the experiment file names (one per direction).
    pub fn to_file(&self, profile: Option<String>, files: &[String]) -> SignalFile {
        let spec = &self.spec;
        let grid = self.grid();
        let mut design = DesignParams { peak: spec.peak, ..Default::default() };
        match &spec.excitation {
            Excitation::Multisine { line_set, phases, crest_iterations, .. } => {
                let (ls, group) = match *line_set {
                    LineSet::Full => (LineSetName::Full, None),
                    LineSet::Odd => (LineSetName::Odd, None),
                    LineSet::RandomOdd { group } => (LineSetName::RandomOdd, Some(group)),
                };
                design.phases = Some(match phases {
                    Phases::Schroeder => PhaseRule::Schroeder,
                    Phases::Random => PhaseRule::Random,
                });
                design.line_set = Some(ls);
                design.group = group;
                design.profile = profile;
                design.crest_iterations = Some(*crest_iterations);
                design.zipper = Some(matches!(spec.layout, Layout::Zipper));
            }
            Excitation::SweptSine { f_start_hz, f_stop_hz } => {
                design.f_start_hz = Some(*f_start_hz);
                design.f_stop_hz = Some(*f_stop_hz);
            }
            Excitation::Prbs { order, clock_samples, band_hz } => {
                design.order = Some(*order);
                design.taps = super::prbs::taps(*order).map(<[u32]>::to_vec);
                design.clock_samples = Some(*clock_samples);
                design.band_hz = band_hz.map(|(a, b)| [a, b]);
            }
            Excitation::Prms { clock_samples, levels, band_hz } => {
                design.clock_samples = Some(*clock_samples);
                design.levels = *levels;
                design.band_hz = band_hz.map(|(a, b)| [a, b]);
            }
        }
        let d = &self.directions;
        SignalFile {
            kind: spec.excitation.kind(),
            fs_hz: spec.fs_hz,
            samples_per_period: spec.samples_per_period,
            period_s: spec.samples_per_period as f64 / spec.fs_hz,
            periods: spec.periods,
            seed: spec.seed,
            design,
            lines: LineList { k: self.harmonics.clone(), freq_hz: self.freq_hz() },
            detection_lines: DetectionList {
                k: self.detection.iter().map(|l| l.k).collect(),
                freq_hz: self.detection.iter().map(|l| grid.freq_hz(l.k)).collect(),
                kind: self.detection.iter().map(|l| if l.odd { Parity::Odd } else { Parity::Even }).collect(),
            },
            channels: self
                .channels
                .iter()
                .map(|c| ChannelFile {
                    name: c.name.clone(),
                    offset: c.offset,
                    amplitude: c.amplitude.clone(),
                    phase_rad: c.phase_rad.clone(),
                    metrics: c.metrics,
                    crest_optimization: c.crest,
                })
                .collect(),
            directions: (0..d.nrows()).map(|i| d.row(i).iter().copied().collect()).collect(),
            directions_condition: self.directions_condition.is_finite().then_some(self.directions_condition),
            experiments: files
                .iter()
                .enumerate()
                .map(|(e, f)| ExperimentRef {
                    file: f.clone(),
                    direction: d.column(e).iter().copied().collect(),
                })
                .collect(),
        }
    }
}
