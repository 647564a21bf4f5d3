//! The platform's body as a solid: a convex polyhedron given by its
//! vertices relative to P (translating with it), validated and built once by
//! parry3d's convex hull, below the parser that reads it
//! (`platform_body`) and the per-pose clearances of [`crate::pose::body`].

use parry3d_f64::math::Vector;
use parry3d_f64::shape::{ConvexPolyhedron, Triangle};

/// A point or vector, design unit (as [`crate::design::Vec3`]).
type Vec3 = nalgebra::Vector3<f64>;

/// Most vertices a body may have.
pub const MAX_BODY_VERTICES: usize = 256;

pub(crate) fn to_parry(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn from_parry(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// A face of the body: its outward unit normal, its plane's offset
/// (n.x = offset on the plane) and its triangles (a fan).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Face {
    pub(crate) normal: Vec3,
    pub(crate) offset: f64,
    pub(crate) triangles: Vec<Triangle>,
}

/// A convex body fixed to the platform, in P's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlatformBody {
    pub(crate) hull: ConvexPolyhedron,
    pub(crate) faces: Vec<Face>,
    /// the largest distance of a vertex from P (a length scale)
    size: f64,
}

/// Why vertices do not make a body.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BodyError {
    /// fewer than 4 or more than [`MAX_BODY_VERTICES`]
    #[error("{0} vertices: expected 4 to {MAX_BODY_VERTICES} (the corners of a convex body)")]
    Count(usize),
    /// all in one plane (or fewer than 4 distinct)
    #[error("the vertices span no volume (all in one plane, or fewer than 4 distinct): a body needs a convex hull with an inside")]
    Flat,
}

impl PlatformBody {
    /// The convex hull of `vertices` (relative to P, design unit).
    pub fn new(vertices: &[Vec3]) -> Result<Self, BodyError> {
        if !(4..=MAX_BODY_VERTICES).contains(&vertices.len()) {
            return Err(BodyError::Count(vertices.len()));
        }
        let size = vertices.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let pts: Vec<Vector> = vertices.iter().map(to_parry).collect();
        let hull = ConvexPolyhedron::from_convex_hull(&pts).ok_or(BodyError::Flat)?;
        let corners = hull.points();
        let adjacent = hull.vertices_adj_to_face();
        let mut faces = Vec::new();
        for f in hull.faces() {
            let first = f.first_vertex_or_edge as usize;
            let ids = &adjacent[first..first + f.num_vertices_or_edges as usize];
            if ids.len() < 3 {
                continue;
            }
            let normal = from_parry(f.normal);
            let p0 = corners[ids[0] as usize];
            let triangles = ids[1..]
                .windows(2)
                .map(|w| Triangle::new(p0, corners[w[0] as usize], corners[w[1] as usize]))
                .collect();
            faces.push(Face {
                normal,
                offset: normal.dot(&from_parry(p0)),
                triangles,
            });
        }
        // a flat hull has no inside: every vertex on one face's plane
        let volume = faces.iter().any(|f| {
            vertices
                .iter()
                .any(|v| f.normal.dot(v) - f.offset < -1e-9 * size.max(1e-300))
        });
        if faces.len() < 4 || !volume {
            return Err(BodyError::Flat);
        }
        Ok(PlatformBody { hull, faces, size })
    }

    /// The largest distance of a vertex from P, design unit.
    pub fn size(&self) -> f64 {
        self.size
    }
}
