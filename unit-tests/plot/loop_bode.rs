//! Unit tests of [`frfkit::plot::loop_bode`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::plot::HouseStyle;
pub(crate) use frfkit::plot::layer::{Axis, Layers, Swatch, canvas};
pub use frfkit::plot::loop_bode::*;
pub(crate) use frfkit::plot::{color, draw_err, log_axis, padded_range, tick, tick_in};
pub(crate) use plotters::prelude::*;

mod tests {
    use super::*;
    use crate::loopshape::margins::margins;
    use std::f64::consts::TAU;

    #[test]
    fn the_critical_margins_are_labelled_with_their_values() {
        // L = 10/(s(s + 1)(s + 5)): GM = 3 (9.54 dB) at √5 rad/s, one gain crossover
        let f: Vec<f64> = (0..200).map(|i| 10f64.powf(-2.5 + 3.0 * i as f64 / 199.0)).collect();
        let l: Vec<C64> = f
            .iter()
            .map(|&f| {
                let s = C64::new(0.0, TAU * f);
                10.0 / (s * (s + 1.0) * (s + 5.0))
            })
            .collect();
        let m = margins(&f, &l).unwrap();
        let curve = LoopCurve {
            label: "L",
            freq_hz: &f,
            l: &l,
            gain_crossings: m.gain_crossings.iter().map(|g| (g.f_hz, g.phase_margin_deg)).collect(),
            phase_crossings: m.phase_crossings.iter().map(|p| (p.f_hz, p.gain_margin_db)).collect(),
            critical: (Some(0), Some(0)),
        };
        let svg = loop_bode_svg("t", &[curve]).unwrap();
        let pm = m.phase_margin.unwrap();
        assert!(svg.contains(&format!("PM {:.1}° @ {:.3} Hz", pm.phase_margin_deg, pm.f_hz)), "PM label");
        assert!(svg.contains(&format!("GM 9.54 dB @ {:.3} Hz", 5f64.sqrt() / TAU)), "GM label");
    }
}
