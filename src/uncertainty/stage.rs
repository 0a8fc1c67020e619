//! `uncertainty` and `uncertainty check` as library calls: [`build`] turns a set of FRFs and a
//! nominal into an uncertainty model with its bounds, figures and summary; [`check`] tests a
//! controller design for robust stability against one.

use super::figures::figures;
use super::file::{BoundOn, GivenNominal, Model, NoiseCorrection, NominalKind, NominalSource, RobustCheck};
use super::{Structure, at_line, center_nominal, check_set, radii, robust_check, weight};
use crate::C64;
use crate::control::Design;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::io::layout::nest;
use crate::io::names::file_name;
use crate::lti::StateSpace;
use crate::stage::{Figure, Notes};
use nalgebra::DMatrix;

/// A nominal plant.
#[derive(Debug, Clone)]
pub enum Nominal {
    /// A measured or modelled FRF (on the set's lines), with its name.
    Frf(Frf, String),
    /// A model evaluated at the set's lines, with its name.
    Model(StateSpace, String),
    /// Per element and line, the centre of the minimal enclosing circle of the set (§3.8.1).
    Center,
}

/// What to build.
#[derive(Debug, Clone)]
pub struct BuildRequest {
    /// How the plants are perturbed around the nominal.
    pub structure: Structure,
    /// The nominal.
    pub nominal: Nominal,
    /// With the centre nominal: a given nominal to compare against.
    pub given: Option<Nominal>,
    /// Leave out the spread the FRFs' noise explains at this confidence (needs std).
    pub noise_p: Option<f64>,
    /// Pole–zero pairs of the rational overbound (0: a constant).
    pub order: usize,
    /// Lines (Hz) at which the Nyquist figures draw the discs (default: five spread).
    pub discs: Option<Vec<f64>>,
    /// Names of the FRFs of the set (their files).
    pub names: Vec<String>,
    /// Draw the figures.
    pub plot: bool,
}

/// What [`build`] made.
#[derive(Debug, Clone)]
pub struct BuildReport {
    /// The body of `frfkit/uncertainty@1`.
    pub model: Model,
    /// The radius and its bounds (Figure 4.15) and, per element, the set with discs around the
    /// nominal (Figure 3.12), when asked for.
    pub figures: Vec<Figure>,
    /// The summary.
    pub notes: Notes,
}

/// The nominal's response per line of `like`, its kind and name; checked to have the set's
/// channels and lines.
fn nominal_matrices(n: &Nominal, set: &[Frf]) -> Result<(Vec<DMatrix<C64>>, NominalKind, Option<String>)> {
    let like = &set[0];
    let (frf, kind, name) = match n {
        Nominal::Center => return Ok((center_nominal(set), NominalKind::Center, None)),
        Nominal::Frf(f, name) => (f.clone(), NominalKind::Frf, name),
        Nominal::Model(m, name) => {
            (Frf::from_model(m, &like.freq_hz).map_err(|e| e.context(name))?, NominalKind::Model, name)
        }
    };
    if frf.inputs != like.inputs || frf.outputs != like.outputs {
        return Err(Error::data(format!(
            "{name}: the nominal maps {:?} → {:?}, the set {:?} → {:?}",
            frf.inputs, frf.outputs, like.inputs, like.outputs
        )));
    }
    check_set(&[like, &frf], &["the set".into(), name.clone()])?;
    let m = (0..frf.freq_hz.len()).map(|l| at_line(&frf, l)).collect();
    Ok((m, kind, Some(name.clone())))
}

/// The uncertainty that covers `set` around the nominal (module doc of [`super`]), with its
/// static bound and rational overbound.
///
/// # Errors
/// FRFs of different channels or lines, a nominal that does not match them, a 0 Hz line, a
/// given nominal without the centre one, a noise level outside (0, 1), a disc line that is not
/// one of the set's, and what the bound fit refuses.
///
/// # Panics
/// Never: a corrected radius exists only with a noise level.
pub fn build(req: &BuildRequest, set: &[Frf]) -> Result<BuildReport> {
    check_set(&set.iter().collect::<Vec<_>>(), &req.names)?;
    let center = matches!(req.nominal, Nominal::Center);
    if req.given.is_some() && !center {
        return Err(
            Error::usage("a given nominal is compared with the centre nominal only").with_field("given")
        );
    }
    let mut notes = Notes::new();
    let (nominal, kind, file) = nominal_matrices(&req.nominal, set)?;
    if center && req.structure != Structure::Additive {
        notes.info("note: the centre nominal minimises additive radii; for a multiplicative structure it is a heuristic");
    }
    let rad = radii(req.structure, &nominal, set, req.noise_p)?;
    if req.noise_p.is_some() && rad.corrected.is_none() {
        notes.warn("no FRF of the set carries std: the radius is not corrected for noise");
    }
    let noise = rad.corrected.as_ref().map(|(r, e)| NoiseCorrection {
        p: req.noise_p.expect("corrected only with p"),
        radius: r.clone(),
        elementwise_radius: e.clone(),
    });
    let (bound_on, bounded) = match &noise {
        Some(n) => (BoundOn::NoiseCorrected, n.radius.clone()),
        None => (BoundOn::Raw, rad.radius.clone()),
    };
    let freq = &set[0].freq_hz;
    if freq.iter().any(|f| *f <= 0.0) {
        return Err(Error::data(
            "the set has a 0 Hz line: the rational bound needs positive lines (select lines first)",
        ));
    }
    let static_bound = bounded.iter().copied().fold(0.0, f64::max);
    let fit = weight::overbound(freq, &bounded, req.order)?;
    let given_nominal = match &req.given {
        Some(g) => {
            let (n, _, name) = nominal_matrices(g, set)?;
            let r = radii(req.structure, &n, set, req.noise_p)?;
            let rg = r.corrected.map_or(r.radius.clone(), |c| c.0);
            let sg = rg.iter().copied().fold(0.0, f64::max);
            let ratios: Vec<f64> =
                bounded.iter().zip(&rg).filter(|(_, g)| **g > 0.0).map(|(c, g)| c / g).collect();
            let mean = if ratios.is_empty() { 1.0 } else { ratios.iter().sum::<f64>() / ratios.len() as f64 };
            Some(GivenNominal {
                file: name.unwrap_or_default(),
                radius: r.radius,
                static_bound: sg,
                static_reduction_pct: if sg > 0.0 { 100.0 * (1.0 - static_bound / sg) } else { 0.0 },
                mean_reduction_pct: 100.0 * (1.0 - mean),
            })
        }
        None => None,
    };
    let (ny, nu, nf) = set[0].shape();
    let flat = crate::frf::flatten_matrices(&nominal, ny, nu);
    let model = Model {
        structure: req.structure,
        inputs: set[0].inputs.clone(),
        outputs: set[0].outputs.clone(),
        freq_hz: freq.clone(),
        nominal: NominalSource { kind, file },
        nominal_re: nest(&flat.iter().map(|c| c.re).collect::<Vec<_>>(), ny, nu, nf),
        nominal_im: nest(&flat.iter().map(|c| c.im).collect::<Vec<_>>(), ny, nu, nf),
        set: req.names.clone(),
        radius: rad.radius.clone(),
        worst_frf: rad.worst.clone(),
        elementwise_radius: rad.elementwise.clone(),
        noise,
        given_nominal,
        bound_on,
        static_bound,
        weight: fit,
    };
    let figures = if req.plot { figures(req.discs.as_deref(), &model, set, &nominal)? } else { Vec::new() };
    notes.extend(model.notes());
    Ok(BuildReport { model, figures, notes })
}

impl Model {
    /// The summary: the largest radius and where, the noise correction, the comparison with a
    /// given nominal, the bounds.
    pub fn notes(&self) -> Notes {
        let mut n = Notes::new();
        let (kmax, rmax) =
            self.radius.iter().enumerate().fold((0, 0.0), |a, (k, &r)| if r > a.1 { (k, r) } else { a });
        n.info(format!(
            "{} uncertainty of {} FRF(s) around the {} nominal: largest radius {rmax:.4e} at {} Hz ({})",
            self.structure.name(),
            self.set.len(),
            self.nominal.kind.name(),
            self.freq_hz[kmax],
            file_name(&self.set[self.worst_frf[kmax]])
        ));
        if let Some(c) = &self.noise {
            let m = c.radius.iter().copied().fold(0.0, f64::max);
            n.info(format!("  without what noise explains (p = {}): largest radius {m:.4e}", c.p));
        }
        if let Some(g) = &self.given_nominal {
            n.info(format!(
                "  versus the given nominal {}: static bound {:.4e} → {:.4e} ({:.1} % less conservative; {:.1} % on average over the lines)",
                g.file, g.static_bound, self.static_bound, g.static_reduction_pct, g.mean_reduction_pct
            ));
        }
        let w = &self.weight;
        n.info(format!(
            "  static bound γ = {:.4e}; rational weight of order {}: gain {:.4e}, zeros {:?} Hz, poles {:?} Hz, mean excess {:.2} dB (certified on {} points)",
            self.static_bound, w.order, w.weight.gain, w.weight.zeros_hz, w.weight.poles_hz, w.mean_excess_db, w.certified_points
        ));
        n
    }
}

/// A controller design with the plant channels it is for and its name.
#[derive(Debug, Clone, Copy)]
pub struct CheckedController<'a> {
    /// The design (its discretisation decides how it is evaluated).
    pub design: &'a Design,
    /// The plant inputs (the controller's outputs).
    pub inputs: &'a [String],
    /// The plant outputs (the controller's inputs).
    pub outputs: &'a [String],
    /// Its name (file), for messages.
    pub source: &'a str,
}

/// Robust stability of `controller` against `model` (read from `source`): the structure's test
/// with the radius at the lines, the static bound and the rational weight.
///
/// # Errors
/// A controller for other channels, a line above the controller's Nyquist frequency, and what
/// [`robust_check`] refuses.
pub fn check(model: &Model, source: &str, controller: CheckedController) -> Result<RobustCheck> {
    if controller.inputs != model.inputs.as_slice() || controller.outputs != model.outputs.as_slice() {
        return Err(Error::data(format!(
            "{}: the controller is for {:?} → {:?}, the uncertainty model for {:?} → {:?}",
            controller.source, controller.outputs, controller.inputs, model.outputs, model.inputs
        )));
    }
    if let Some((dt, _)) = controller.design.discrete
        && let Some(bad) = model.freq_hz.iter().find(|&&f| f * dt > 0.5)
    {
        return Err(Error::usage(format!(
            "{source}: line {bad} Hz lies above the controller's Nyquist frequency"
        )));
    }
    robust_check(model, &controller.design.controller()?, source)
}

impl BuildReport {
    /// The headline numbers (docs/cli.md, `uncertainty`): `frfs` (members of the set), `lines`,
    /// the largest radius and its line (`max_radius`, `max_radius_f_hz`), `static_bound`, and the
    /// rational overbound's `weight_order` and `weight_max_excess_db`.
    pub fn values(&self) -> crate::stage::Values {
        let m = &self.model;
        let mut v = crate::stage::Values::new();
        v.insert("frfs".into(), m.set.len().into());
        v.insert("lines".into(), m.freq_hz.len().into());
        if let Some((l, r)) = m.radius.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) {
            v.insert("max_radius".into(), (*r).into());
            v.insert("max_radius_f_hz".into(), m.freq_hz[l].into());
        }
        v.insert("static_bound".into(), m.static_bound.into());
        v.insert("weight_order".into(), m.weight.order.into());
        v.insert("weight_max_excess_db".into(), m.weight.max_excess_db.into());
        v
    }
}

impl RobustCheck {
    /// The headline numbers of the check (docs/cli.md, `uncertainty check`): per test
    /// (`radius_at_the_lines`, `static_bound`, `rational_weight`) its `peak`, `f_hz`, `margin`
    /// (when defined) and `robustly_stable`.
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        for (key, p) in [
            ("radius_at_the_lines", &self.lines),
            ("static_bound", &self.static_bound),
            ("rational_weight", &self.weight),
        ] {
            v.insert(format!("{key}.peak"), p.peak.into());
            v.insert(format!("{key}.f_hz"), p.f_hz.into());
            if let Some(m) = p.margin {
                v.insert(format!("{key}.margin"), m.into());
            }
            v.insert(format!("{key}.robustly_stable"), p.robustly_stable.into());
        }
        v
    }

    /// The three tests, one line each.
    pub fn notes(&self) -> Notes {
        let mut n = Notes::new();
        n.info(format!("robust stability ({} uncertainty, {} < 1):", self.structure.name(), self.test));
        for (what, p) in [
            ("radius at the lines", &self.lines),
            ("static bound", &self.static_bound),
            ("rational weight", &self.weight),
        ] {
            n.info(format!(
                "  {what:<20} peak {:.4} @ {:.3} Hz, margin {} — {}",
                p.peak,
                p.f_hz,
                p.margin.map_or("unbounded (zero weight)".to_string(), |m| format!("{m:.3}")),
                if p.robustly_stable { "robustly stable" } else { "NOT robustly stable" }
            ));
        }
        n
    }
}
