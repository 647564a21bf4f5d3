//! What `cspr optimise` warns about once the search is over, beside its
//! summary line: a robustness result the first-order model does not vouch
//! for.

/// Warnings about a robustness section's result: a bound that holds to first
/// order but not by the direct kinematics at the worst grid point; a
/// first-order model off by more than 10 % there (the placement error is not
/// small for this design) or with unconverged solves; a bound so large it
/// looks like degrees.
pub(super) fn warn_about_robustness(r: &crate::report::optimise::RobustnessReport, unit: crate::spec::Unit) {
    use crate::plot::fmt_sig;
    let c = &r.optimum;
    if let (Some(bound), Some(nonlinear)) = (r.settings.max_rotation, c.nonlinear) {
        if c.rotation <= bound
            && nonlinear > bound
            && r.settings.statistic == crate::workspace::evaluator::Statistic::Max
        {
            eprintln!(
                "warning: the robustness bound {} rad holds to first order ({} rad), but the direct kinematics at \
                 the worst grid point gives {} rad (ratio {}): lower max_rotation by that ratio if the bound must \
                 hold for the built robot",
                fmt_sig(bound, 4),
                fmt_sig(c.rotation, 6),
                fmt_sig(nonlinear, 6),
                c.ratio.map_or("n/a".into(), |x| fmt_sig(x, 4))
            );
        }
    }
    for (which, c) in [("optimum", &r.optimum), ("initial design", &r.initial)] {
        let off = c.ratio.is_some_and(|x| (x - 1.0).abs() > 0.1);
        if off || c.unconverged > 0 {
            eprintln!(
                "warning: at the {which}'s worst grid point the first-order tolerance model is {} (nonlinear / \
                 first order = {}, {} of {} solves unconverged): placement_error = {} {unit} is not small for this \
                 design; check with cspr tolerance, or use a smaller one",
                if off { "off by more than 10 %" } else { "uncertain" },
                c.ratio.map_or("n/a".into(), |x| fmt_sig(x, 4)),
                c.unconverged,
                c.samples + 64,
                fmt_sig(r.settings.placement_error, 6),
            );
        }
    }
    if let Some(bound) = r.settings.max_rotation.filter(|&b| b > 0.5) {
        eprintln!(
            "note: robustness.max_rotation = {} rad is {} deg: the bound is in rad",
            fmt_sig(bound, 4),
            fmt_sig(bound.to_degrees(), 4)
        );
    }
}
