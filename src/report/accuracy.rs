//! The accuracy budget in words: what `cspr workspace` and `cspr optimise`
//! say on stderr, and what the page shows, from the same
//! [`AccuracyBudget`].

use crate::plot::fmt_sig;
use crate::spec::Unit;
use crate::workspace::accuracy::{AccuracyBudget, Binding};

/// A point as the sentences (and the failures' messages) write it:
/// "(250, 250, -500) mm".
pub(crate) fn point(p: &[f64; 3], unit: Unit) -> String {
    format!(
        "({}, {}, {}) {unit}",
        fmt_sig(p[0], 6),
        fmt_sig(p[1], 6),
        fmt_sig(p[2], 6)
    )
}

/// One sentence per question the spec's `accuracy` section asks, over
/// `over` ("the task grid"): the actuator accuracy needed, the platform
/// errors of the given one, or why none suffices (a singular point).
pub fn sentences(a: &AccuracyBudget, unit: Unit, over: &str) -> Vec<String> {
    let mut out = Vec::new();
    let v = |x: f64| fmt_sig(x, 4);
    if a.singular_points > 0 {
        out.push(format!(
            "the design is singular at {} of the {} points of {over} (first at {}): no actuator accuracy holds \
             the platform there",
            a.singular_points,
            a.points,
            point(&a.sigma_p_max_at, unit)
        ));
    }
    let mut asked = Vec::new();
    if let Some(p) = a.position {
        asked.push(format!("the position within {} {unit}", v(p)));
    }
    if let Some(r) = a.rotation {
        asked.push(format!("the rotation within {} rad", v(r)));
    }
    if let (Some(e), Some(at), Some(by)) = (
        a.required_actuator_error,
        a.required_actuator_error_at,
        a.required_actuator_error_by,
    ) {
        if a.singular_points == 0 {
            out.push(format!(
                "to hold {} at every point of {over}, every actuator must be accurate to {} {unit} (the {} \
                 bound binds, at {})",
                asked.join(" and "),
                v(e),
                match by {
                    Binding::Position => "position",
                    Binding::Rotation => "rotation",
                },
                point(&at, unit)
            ));
        }
    }
    if let Some(d) = a.actuator_error {
        let mut parts = Vec::new();
        if let (Some(e), Some(at)) = (a.position_error, a.position_error_at) {
            parts.push(format!("a position error of {} {unit} (at {})", v(e), point(&at, unit)));
        }
        if let (Some(e), Some(at)) = (a.rotation_error, a.rotation_error_at) {
            parts.push(format!("a rotation of {} rad (at {})", v(e), point(&at, unit)));
        }
        if !parts.is_empty() {
            out.push(format!(
                "actuators accurate to {} {unit} give at worst {} over {over}",
                v(d),
                parts.join(" and ")
            ));
        }
    }
    out
}
