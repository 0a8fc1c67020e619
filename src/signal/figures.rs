//! The figure of a designed signal: one period of every distinct waveform and its amplitude
//! spectrum. Plain arrays go to [`crate::plot`].

use super::lines::show;
use super::{ChannelDesign, Signal};
use crate::error::Result;
use crate::plot::spectrum::{Channel, signal_svg};

/// One period of every distinct base waveform of `sig` and its amplitude spectrum (direction
/// designs share one waveform: it is drawn once, as the base signal).
pub(super) fn signal(sig: &Signal) -> Result<String> {
    let mut picked: Vec<(&ChannelDesign, Vec<usize>)> = Vec::new();
    for c in &sig.channels {
        if !picked.iter().any(|(k, _)| k.waveform == c.waveform) {
            let own =
                sig.harmonics.iter().zip(&c.amplitude).filter(|(_, a)| **a > 0.0).map(|(k, _)| *k).collect();
            picked.push((c, own));
        }
    }
    let shared = picked.len() == 1 && sig.channels.len() > 1;
    let chans: Vec<Channel> = picked
        .iter()
        .map(|(c, l)| Channel {
            label: if shared { "base signal s(t)" } else { &c.name },
            period: &c.waveform,
            lines: l,
        })
        .collect();
    let spec = &sig.spec;
    let title = format!(
        "{} · fs = {} Hz · N = {} · {} lines",
        spec.excitation.kind_name(),
        show(spec.fs_hz),
        spec.samples_per_period,
        sig.harmonics.len()
    );
    signal_svg(&title, spec.fs_hz, &chans)
}
