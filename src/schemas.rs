//! JSON Schemas (draft 2020-12) of cspr's input and output formats (the
//! design spec, points file and optimisation spec; the reports of `cspr
//! optimise`, `analyse`, `workspace`, `profile`, `map`, `dkp`, `errors`, `tolerance`, `trajectory`, `pareto` and `sweep`),
//! generated from the Rust types with schemars: what `cspr schemas` writes
//! and what `schemas/` at the top of the repository holds (a test checks the
//! committed files against these).

use schemars::generate::SchemaSettings;
use schemars::JsonSchema;

use crate::report::compare::CompareReport;
use crate::report::direct::DkReport;
use crate::report::errors::ErrorReport;
use crate::report::optimise::OptimiseReport;
use crate::report::pareto::ParetoReport;
use crate::report::sweep::SweepReport;
use crate::report::tolerance::{ToleranceGridReport, ToleranceReport};
use crate::report::trajectory::TrajectoryReport;
use crate::report::{AnalyseReport, MapReport, ProfileReport, WorkspaceReport};
use crate::spec::optimise::OptimiseSpec;
use crate::spec::{DesignSpec, PointsSpec};

/// Schema of an input format (what the parser accepts: defaults optional).
fn input<T: JsonSchema>() -> schemars::Schema {
    SchemaSettings::draft2020_12()
        .for_deserialize()
        .into_generator()
        .into_root_schema_for::<T>()
}

/// Schema of an output format (what the writer produces).
fn output<T: JsonSchema>() -> schemars::Schema {
    SchemaSettings::draft2020_12()
        .for_serialize()
        .into_generator()
        .into_root_schema_for::<T>()
}

/// Every schema: (file name, pretty JSON with a trailing newline).
pub fn all() -> Vec<(&'static str, String)> {
    let pretty = |s: schemars::Schema| {
        let mut t = serde_json::to_string_pretty(&s).expect("schemas serialise");
        t.push('\n');
        t
    };
    vec![
        ("design-spec.schema.json", pretty(input::<DesignSpec>())),
        ("points.schema.json", pretty(input::<PointsSpec>())),
        ("optimise-spec.schema.json", pretty(input::<OptimiseSpec>())),
        ("optimise-report.schema.json", pretty(output::<OptimiseReport>())),
        ("analyse-report.schema.json", pretty(output::<AnalyseReport>())),
        ("workspace-report.schema.json", pretty(output::<WorkspaceReport>())),
        ("profile-report.schema.json", pretty(output::<ProfileReport>())),
        ("map-report.schema.json", pretty(output::<MapReport>())),
        ("dkp-report.schema.json", pretty(output::<DkReport>())),
        ("errors-report.schema.json", pretty(output::<ErrorReport>())),
        ("tolerance-report.schema.json", pretty(output::<ToleranceReport>())),
        (
            "tolerance-grid-report.schema.json",
            pretty(output::<ToleranceGridReport>()),
        ),
        ("trajectory-report.schema.json", pretty(output::<TrajectoryReport>())),
        ("pareto-report.schema.json", pretty(output::<ParetoReport>())),
        ("sweep-report.schema.json", pretty(output::<SweepReport>())),
        ("compare-report.schema.json", pretty(output::<CompareReport>())),
    ]
}
