//! The figures of the stage: the simulated time series.

use crate::error::Result;
use crate::io::experiment::Experiment;
use crate::lti::StateSpace;
use crate::plot::time::{Panel, Trace, time_series_svg};

pub(super) fn figure(
    plant_source: &str,
    plant: &StateSpace,
    reference: &Experiment,
    out: &super::SimOutput,
    closed: bool,
) -> Result<String> {
    // closed loop: each set-point with its measured output; open loop: each reference with the
    // logged input it drives; then the remaining signals one panel each
    let mut panels: Vec<Panel> = Vec::new();
    let (paired_names, paired) = if closed { (&plant.outputs, &out.y) } else { (&plant.inputs, &out.u) };
    for (i, (n, v)) in paired_names.iter().zip(paired).enumerate() {
        panels.push(Panel {
            y_desc: n.clone(),
            traces: vec![
                Trace { label: &reference.names[i], values: &reference.columns[i] },
                Trace { label: n, values: v },
            ],
        });
    }
    let (rest_names, rest) = if closed { (&plant.inputs, &out.u) } else { (&plant.outputs, &out.y) };
    for (n, v) in rest_names.iter().zip(rest) {
        panels.push(Panel { y_desc: n.clone(), traces: vec![Trace { label: n, values: v }] });
    }
    let title =
        format!("{} simulation of {}", if closed { "Closed-loop" } else { "Open-loop" }, plant_source);
    time_series_svg(&title, reference.fs_hz, reference.t0, &panels)
}
