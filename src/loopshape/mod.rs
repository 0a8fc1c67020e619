//! Loop shaping on measured FRFs (thesis §4.2, §4.5, §5.2.5): controllers built from blocks
//! ([`crate::control`]), the stability margins of a loop known at measured lines ([`margins`]), and
//! the equivalent plant of sequential loop closing ([`slc`], eq. 5.13). The controller notion
//! (any controller file, the discretised controller) and the closed loop per line are
//! [`crate::control`]'s.

pub mod design;
pub mod export;
mod figures;
pub mod file;
pub mod interp;
pub mod margins;
pub mod slc;
mod stage;
#[doc(hidden)]
pub mod summary;
pub mod time;

pub use export::{ExportReport, ExportRequest, export};
pub use stage::{
    AnalyseReport, AnalyseRequest, Compared, Decoupling, DesignRequest, IntervalRequest, TimeDomainRequest,
    TuningRequest, analyse, design,
};
