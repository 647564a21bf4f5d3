//! The platform's body (a convex polyhedron given by its vertices relative
//! to P, translating with it) against the six cables at one pose: no cable
//! may enter it except at its own attachment point. Distances come from
//! parry3d (exact segment / convex-shape queries; its convex hull builds the
//! body); the rule for a cable attached on the body's surface is this
//! module's:
//!
//! - an attachment point B_i outside the body: the clearance is the distance
//!   from the cable's segment [B_i, a_i] to the body (0 where it enters);
//! - B_i on the body's surface: the cable must leave through one of the
//!   faces that meet at B_i (the body lies behind every face's plane, so a
//!   cable leaving through one never comes back); it enters when it points
//!   behind all of them. Its clearance is then the distance from the cable
//!   to the faces that do not meet at B_i (0 when it enters);
//! - B_i inside the body: the cable enters (clearance 0).

use parry3d_f64::math::Pose;
use parry3d_f64::query::{distance, PointQuery};
use parry3d_f64::shape::Segment;

use crate::design::{Design, Vec3};
use crate::hull::to_parry;
pub use crate::hull::{BodyError, PlatformBody, MAX_BODY_VERTICES};

/// The cable nearest the body at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyClearance {
    /// the smallest clearance of a cable from the body, design unit (0: a
    /// cable enters it)
    pub distance: f64,
    /// that cable, 0-based (the first on a tie)
    pub cable: usize,
}

/// Cable i's clearance from the body with P at `p` (see the module docs).
pub fn cable_body_clearance(design: &Design, body: &PlatformBody, p: &Vec3, i: usize) -> f64 {
    // in the body's frame: the cable from b_i to a_i - p
    let (b, a) = (design.b()[i], design.a()[i] - p);
    let tol = 1e-9 * body.size().max(design.scale());
    let id = Pose::identity();
    let at_b = body.hull.distance_to_point(&id, to_parry(&b), true);
    let cable = Segment::new(to_parry(&b), to_parry(&a));
    if at_b > tol {
        return distance(&id, &cable, &id, &body.hull).map_or(0.0, |d| d.distance);
    }
    // B_i on the surface (or inside): it leaves through a face through B_i
    // when it points in front of that face's plane (by more than an angle
    // of 1e-9 rad)
    let direction = (a - b).normalize();
    let leaves = body
        .faces
        .iter()
        .filter(|f| (f.normal.dot(&b) - f.offset).abs() <= tol)
        .any(|f| f.normal.dot(&direction) > 1e-9);
    if !leaves {
        return 0.0;
    }
    body.faces
        .iter()
        .filter(|f| (f.normal.dot(&b) - f.offset).abs() > tol)
        .flat_map(|f| f.triangles.iter())
        .map(|t| distance(&id, &cable, &id, t).map_or(0.0, |d| d.distance))
        .fold(f64::INFINITY, f64::min)
}

/// The cable nearest the body with P at `p`.
pub fn body_clearance(design: &Design, body: &PlatformBody, p: &Vec3) -> BodyClearance {
    let mut best = BodyClearance {
        distance: f64::INFINITY,
        cable: 0,
    };
    for i in 0..6 {
        let d = cable_body_clearance(design, body, p, i);
        if d < best.distance {
            best = BodyClearance { distance: d, cable: i };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(h: f64) -> Vec<Vec3> {
        (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 == 0 { -h } else { h },
                    if k & 2 == 0 { -h } else { h },
                    if k & 4 == 0 { -h } else { h },
                )
            })
            .collect()
    }

    #[test]
    fn bodies_need_a_volume() {
        assert!(PlatformBody::new(&cube(0.1)).is_ok());
        assert_eq!(PlatformBody::new(&cube(0.1)[..3]).unwrap_err(), BodyError::Count(3));
        let flat: Vec<Vec3> = cube(0.1).into_iter().map(|v| Vec3::new(v.x, v.y, 0.0)).collect();
        assert_eq!(PlatformBody::new(&flat).unwrap_err(), BodyError::Flat);
        let b = PlatformBody::new(&cube(0.1)).unwrap();
        assert_eq!(b.faces.len(), 6);
        for f in &b.faces {
            assert!((f.offset - 0.1).abs() < 1e-12 && f.triangles.len() == 2, "{f:?}");
        }
    }
}
