//! What every CAD export draws: the design's exit points A_i, its platform
//! at one position P (attachment points P + b_i) and the task box.

use crate::design::{Design, Vec3};

/// The cable pairs (1,2), (3,4), (5,6), zero-based: each pair and its two
/// cables form one parallelogram.
pub const PAIRS: [(usize, usize); 3] = [(0, 1), (2, 3), (4, 5)];

/// Where the platform is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// at the centre of the task box (the input's `workspace.box`)
    TaskBoxCentre,
    /// no task box: below the exit points (see [`below_exit_points`])
    BelowExitPoints,
}

/// A design placed for drawing: the platform's reference point P and the
/// task box, if the input has one.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    /// the design
    pub design: &'a Design,
    /// the task box (min, max corners), design unit
    pub task_box: Option<(Vec3, Vec3)>,
    /// the platform's reference point P, design unit
    pub platform: Vec3,
    /// how P was chosen
    pub placement: Placement,
}

impl<'a> Scene<'a> {
    /// The design with its platform at the task box centre, or below the
    /// exit points when there is no task box.
    pub fn new(design: &'a Design, task_box: Option<(Vec3, Vec3)>) -> Self {
        let (platform, placement) = match &task_box {
            Some((lo, hi)) => (0.5 * (lo + hi), Placement::TaskBoxCentre),
            None => (below_exit_points(design.a()), Placement::BelowExitPoints),
        };
        Scene {
            design,
            task_box,
            platform,
            placement,
        }
    }

    /// The attachment point B_i at the drawn position: P + b_i.
    pub fn attachment(&self, i: usize) -> Vec3 {
        self.platform + self.design.b()[i]
    }

    /// The attachment points' order around the platform outline (see
    /// [`outline_order`]).
    pub fn outline(&self) -> [usize; 6] {
        outline_order(self.design.b())
    }

    /// One line that says where the platform is drawn and why.
    pub fn placement_note(&self) -> String {
        let p = fmt_point(&self.platform);
        match self.placement {
            Placement::TaskBoxCentre => format!("platform P at the task box centre {p}"),
            Placement::BelowExitPoints => format!(
                "platform P at {p}: no task box in the input, so below the exit points (their centroid in x and \
                 y, half their largest horizontal distance from it below the lowest)"
            ),
        }
    }
}

/// A point as `(x, y, z)`, shortest round-trip numbers.
pub fn fmt_point(p: &Vec3) -> String {
    use crate::spec::fmt_num;
    format!("({}, {}, {})", fmt_num(p.x), fmt_num(p.y), fmt_num(p.z))
}

/// The platform position without a task box: the exit points' centroid in x
/// and y, half their largest horizontal distance from that centroid below
/// the lowest exit point.
pub fn below_exit_points(a: &[Vec3; 6]) -> Vec3 {
    let c = a.iter().sum::<Vec3>() / 6.0;
    let reach = a
        .iter()
        .map(|p| ((p.x - c.x).powi(2) + (p.y - c.y).powi(2)).sqrt())
        .fold(0.0, f64::max);
    let lowest = a.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    Vec3::new(c.x, c.y, lowest - 0.5 * reach)
}

/// The attachment points in the order of their angle about their centroid
/// in the x-y plane (counter-clockwise, starting just past -x): the
/// platform's outline.
pub fn outline_order(b: &[Vec3; 6]) -> [usize; 6] {
    let mid = b.iter().sum::<Vec3>() / 6.0;
    let mut order = [0, 1, 2, 3, 4, 5];
    let angle = |k: usize| (b[k].y - mid.y).atan2(b[k].x - mid.x);
    order.sort_by(|&p, &q| angle(p).total_cmp(&angle(q)));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_at_the_box_centre_or_below_the_exit_points() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let lo = Vec3::new(-1.0, -2.0, -3.0);
        let hi = Vec3::new(3.0, 2.0, -1.0);
        let s = Scene::new(&d, Some((lo, hi)));
        assert_eq!(s.platform, Vec3::new(1.0, 0.0, -2.0));
        assert_eq!(s.placement, Placement::TaskBoxCentre);
        assert_eq!(s.attachment(3), s.platform + d.b()[3]);
        let s = Scene::new(&d, None);
        assert_eq!(s.placement, Placement::BelowExitPoints);
        let lowest = d.a().iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        assert!(s.platform.z < lowest);
    }

    #[test]
    fn outline_goes_round_once() {
        let b = [0.0f64, 60.0, 120.0, 180.0, 240.0, 300.0].map(|deg: f64| {
            let r = deg.to_radians();
            Vec3::new(r.cos(), r.sin(), 0.0)
        });
        // listed out of order: 0, 180, 60, 240, 120, 300 degrees
        let shuffled = [b[0], b[3], b[1], b[4], b[2], b[5]];
        let o = outline_order(&shuffled);
        // counter-clockwise from just past -x: 240, 300, 0, 60, 120, 180 degrees
        assert_eq!(o, [3, 5, 0, 2, 4, 1]);
    }
}
