//! SSP 1.0 (System Structure and Parameterization): a system as a `.ssp` archive that
//! other tools read, and back.
//!
//! [`export_ssp`] writes a [`Scenario`] (one run) as
//! - `SystemStructure.ssd`: one system whose components are the instances, in
//!   stepping order, with the connectors the system uses (connected or recorded),
//!   their start values as inline parameter sets, the connections, and the default
//!   experiment;
//! - `resources/<model>.fmu`: each FMU once.
//!
//! SSP 1.0 has no place for a communication step or a master algorithm, so they ride
//! in an annotation of the default experiment (type [`ANNOTATION_TYPE`]), with the
//! recorded variables:
//!
//! ```xml
//! <ssc:Annotation type="org.fault-tolerant-vibration-control.harness">
//!   <h:Experiment xmlns:h="urn:fault-tolerant-vibration-control:harness:1"
//!                 stepSize="0.0001" ordering="gauss-seidel" outputInterval="0.001">
//!     <h:StepChange from="5.0" stepSize="1e-5"/>
//!     <h:Record variable="plant.y"/>
//!   </h:Experiment>
//! </ssc:Annotation>
//! ```
//!
//! [`load_ssp`] reads such a file, or any SSP 1.0 file within what the master can run:
//! one system of FMU components (`.fmu` archives inside the package), connections
//! between component connectors without transformations, parameter sets inline or as
//! `.ssv` files in the package (no parameter mappings). Without the annotation the
//! step is the first FMU's default step (else 1e-4 s), the ordering Gauss-Seidel in
//! element order, and every output connector is recorded. Where SSP would silently
//! ignore a parameter naming no variable, this reader refuses it, as the scenario
//! reader does.
//!
//! The parts: [`SsdDef`] is the description as data, [`write_ssd`] and
//! [`parse_ssd`] its XML, [`export_ssp`] a scenario as a package, [`load_ssp`] a
//! package as a scenario.

mod export;
mod load;
mod model;
mod read;
mod write;

use std::path::Path;

pub use export::{describe, export_ssp, SspSummary};
pub use load::load_ssp;
pub use model::*;
pub use read::{parse_ssd, ANNOTATION_ATTRIBUTES};
pub use write::write_ssd;

use crate::error::Result;
use crate::scenario::Scenario;

/// Namespace of the system structure description (`ssd:`).
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// Namespace of the elements SSP files share (`ssc:`).
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// Namespace of parameter values (`ssv:`).
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// Type of the annotation carrying the step, master and recorded variables.
pub const ANNOTATION_TYPE: &str = "org.fault-tolerant-vibration-control.harness";
/// Namespace of that annotation's content.
pub const NS_HARNESS: &str = "urn:fault-tolerant-vibration-control:harness:1";
/// The SSD inside every package.
pub const SSD_FILE: &str = "SystemStructure.ssd";
const FMU_MIME: &str = "application/x-fmu-sharedlibrary";
const PARAMETER_SET_MIME: &str = "application/x-ssp-parameter-set";

/// An SSP package (by its extension) or a scenario file, as a runnable scenario.
pub fn load_any(path: &Path, fmus: Option<&Path>) -> Result<Scenario> {
    if is_ssp(path) {
        load_ssp(path)
    } else {
        Scenario::load(path, fmus)
    }
}

/// Whether `path` names an SSP package (by its extension).
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_ssp_by_extension() {
        assert!(is_ssp(Path::new("loop.ssp")));
        assert!(is_ssp(Path::new("LOOP.SSP")));
        assert!(!is_ssp(Path::new("loop.toml")));
    }
}
