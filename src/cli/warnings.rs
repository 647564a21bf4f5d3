//! Warnings on stderr that several commands give: cables that cross, touch
//! each other or the platform body on the points analysed; a pose the robot
//! cannot rest at or one close to a singularity.

use std::path::Path;

use crate::design::{Design, Vec3};

/// Cable pairs (0-based) as the reports name them: "1-4, 2-5".
fn cable_list(pairs: &[(usize, usize)]) -> String {
    pairs
        .iter()
        .map(|(i, j)| format!("{}-{}", i + 1, j + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A warning on stderr when cables cross `where_` (the exact check of
/// [`crate::workspace::interference`]).
pub(super) fn warn_crossings(path: &Path, pairs: &[(usize, usize)], where_: &str) {
    if !pairs.is_empty() {
        eprintln!(
            "warning: {}: cables {} cross {where_}: the platform cannot be there without them passing \
             through each other (see docs/guide/designing.md, \"Cable interference\")",
            path.display(),
            cable_list(pairs)
        );
    }
}

/// A warning on stderr when the two closest cables come within the cable
/// diameter (they touch) somewhere on the points analysed.
pub(super) fn warn_touching(path: &Path, design: &Design, diameter: f64, closest: Option<(f64, (usize, usize), Vec3)>) {
    if let Some((d, pair, at)) = closest.filter(|c| c.0 < diameter) {
        eprintln!(
            "warning: {}: cables {} come within {} {u} of each other at ({}) {u}, below cable_diameter = {} {u}: \
             they touch",
            path.display(),
            cable_list(&[pair]),
            crate::plot::fmt_sig(d, 4),
            at.iter()
                .map(|&x| crate::plot::fmt_sig(x, 6))
                .collect::<Vec<_>>()
                .join(", "),
            crate::spec::fmt_num(diameter),
            u = design.unit()
        );
    }
}

/// A warning on stderr when a cable enters the platform body, or its axis
/// comes within half the cable diameter of it, somewhere on the points
/// analysed: ((clearance, cable 1-based), where).
pub(super) fn warn_body(path: &Path, design: &Design, diameter: f64, closest: Option<((f64, usize), Vec3)>) {
    let Some(((d, cable), at)) = closest else { return };
    let at = at
        .iter()
        .map(|&x| crate::plot::fmt_sig(x, 6))
        .collect::<Vec<_>>()
        .join(", ");
    let u = design.unit();
    if d <= 0.0 {
        eprintln!(
            "warning: {}: cable {cable} passes through the platform body at ({at}) {u} (see docs/guide/designing.md, \"Cable \
             interference\")",
            path.display()
        );
    } else if d < 0.5 * diameter {
        eprintln!(
            "warning: {}: cable {cable} comes within {} {u} of the platform body at ({at}) {u}, below half the \
             cable_diameter = {} {u}: it touches",
            path.display(),
            crate::plot::fmt_sig(d, 4),
            crate::spec::fmt_num(diameter)
        );
    }
}

/// Warn on stderr when a non-singular pose given by `flag` is one the robot
/// cannot rest at (outside the static equilibrium workspace: a cable would
/// be slack under gravity) or is close to a singularity (the indices are
/// then large, often a sign of a point in the wrong unit).
pub(super) fn warn_about_pose(design: &Design, p: &Vec3, flag: &str) {
    let r = crate::pose::evaluate(design, p);
    if r.singularity().is_some() {
        return;
    }
    let at = format!("{flag} {},{},{}", p.x, p.y, p.z);
    if !r.in_sew {
        let slack = r
            .tensions
            .map(|t| t.iter().copied().fold(f64::INFINITY, f64::min))
            .map(|t| format!(" (smallest tension {} N)", crate::plot::fmt_sig(t, 4)))
            .unwrap_or_default();
        eprintln!(
            "warning: {at} is outside the static equilibrium workspace{slack}: the robot cannot rest there; the \
             analysis is of the geometry alone"
        );
    }
    let pi_a_ratio = (r.pi_a.abs() / design.d_norm_product()).min(1.0);
    let clearance = r.det_m_sup.abs().min(pi_a_ratio);
    if clearance < crate::defaults::NEAR_SINGULAR_CLEARANCE {
        eprintln!(
            "warning: {at} is close to a singularity (clearance {}): the first-order bounds are large there \
             (is the point in {}?)",
            crate::plot::fmt_sig(clearance, 3),
            design.unit()
        );
    }
}

/// The accuracy budget on stderr, one line per sentence (see
/// [`crate::report::accuracy::sentences`]).
pub(super) fn tell_accuracy(a: &crate::workspace::accuracy::AccuracyBudget, unit: crate::spec::Unit, over: &str) {
    for s in crate::report::accuracy::sentences(a, unit, over) {
        eprintln!("accuracy: {s}");
    }
}

/// The size warning of a family's initial design and the impossibility
/// hints of its spec, before a sweep or a front (what `cspr optimise` says
/// before its search).
pub(super) fn warn_before_search(
    path: &Path,
    spec: &crate::spec::optimise::OptimiseSpec,
) -> Result<(), super::CliError> {
    let prepared = crate::optimise::job::prepare(spec, &path.display().to_string()).map_err(|e| match e {
        crate::optimise::job::JobError::Spec(s) => super::CliError::Spec(s),
        crate::optimise::job::JobError::Failed(m) => super::CliError::Other(m),
    })?;
    if let Some(w) = &prepared.size_warning {
        eprintln!(
            "warning: {}: the initial {}",
            path.display(),
            crate::export::one_line(w)
        );
    }
    for h in &prepared.hints {
        eprintln!("hint: {}", crate::export::one_line(&h.message));
    }
    Ok(())
}
