//! Where two cables cross, over a whole region of positions of P (a task
//! box, a map's slice, a profile's line): decided exactly, not at sampled
//! poses, so a crossing between the points of a grid is found too.
//!
//! Cables i and j (u = a_i - b_i, v = a_j - b_j, c = b_j - b_i) meet when
//! p + b_i + t (u - p) = p + b_j + s (v - p) for some s, t in [0, 1], that is
//! (t - s) p = t u - s v - c. Their lines are coplanar only on the plane
//! n.p = n.u, n = c x (u - v) (the signed volume det[u - p, v - p, c] is
//! linear in p; Perreault and Gosselin, J. Mechanisms Robotics 2010). On it
//! the parameters (t, s) of the square map projectively onto the plane, and
//! the two triangles of the square either side of its diagonal become two
//! closed convex cones (derived in docs/paper-notes.md):
//!
//! - t > s: apex a_i - b_j, spanned by -c and u - v - c;
//! - s > t: apex a_j - b_i, spanned by c and v - u + c.
//!
//! A pair crosses somewhere in a convex region iff the region's section by
//! the plane meets one of the cones: clip the section polygon by the cones'
//! half-planes. When n = 0 (c parallel to u - v, as for the tangential
//! symmetric family, or the two cables of one parallelogram) the lines are
//! coplanar at every pose: with u - v = kappa c they meet at t = s = 1/kappa
//! at every pose when kappa >= 1, and otherwise only where both lie on the
//! line p = u + gamma c (collinear: a 1-D overlap test).

use crate::design::{Design, Vec3};
use crate::pose::interference::CABLE_PAIRS;

/// Relative size of n (to |c| |u - v|) below which a pair is taken as
/// degenerate (n = 0): the cables' directions then differ by less than this
/// angle from the plane through both, so they pass within about this
/// fraction of their length of each other.
pub const DEGENERATE: f64 = 1e-9;

/// Most points a section or a clipped section holds: a plane meets a box's
/// 12 edges in at most 6 points, each clip adds at most one.
const MAX_POLY: usize = 16;

/// A convex polygon (or segment, or point) of at most [`MAX_POLY`] points,
/// on the stack: the check of a pair allocates nothing.
#[derive(Debug, Clone, Copy)]
struct Poly {
    pts: [Vec3; MAX_POLY],
    len: usize,
}

impl Poly {
    fn new() -> Self {
        Poly {
            pts: [Vec3::zeros(); MAX_POLY],
            len: 0,
        }
    }
    fn push(&mut self, p: Vec3) {
        if self.len < MAX_POLY {
            self.pts[self.len] = p;
            self.len += 1;
        }
    }
    fn points(&self) -> &[Vec3] {
        &self.pts[..self.len]
    }
    fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// A set of positions of P: a convex region given by its vertices and edges
/// (a box, a rectangle, a segment, a point).
#[derive(Debug, Clone)]
pub struct Region {
    /// the vertices, design unit
    pub vertices: Vec<Vec3>,
    /// the edges, as indices into `vertices`
    pub edges: Vec<(usize, usize)>,
}

impl Region {
    /// The axis-aligned box [lo, hi] (degenerate boxes, flat or a point, too).
    pub fn cuboid(lo: Vec3, hi: Vec3) -> Self {
        let vertices: Vec<Vec3> = (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let mut edges = Vec::new();
        for k in 0..8 {
            for bit in [1, 2, 4] {
                if k & bit == 0 {
                    edges.push((k, k | bit));
                }
            }
        }
        Region { vertices, edges }
    }

    /// The segment [p, q] (a profile's line).
    pub fn segment(p: Vec3, q: Vec3) -> Self {
        Region {
            vertices: vec![p, q],
            edges: vec![(0, 1)],
        }
    }

    /// The horizontal rectangle [x0, x1] x [y0, y1] at height z (a map's slice).
    pub fn rectangle(x: [f64; 2], y: [f64; 2], z: f64) -> Self {
        Region {
            vertices: vec![
                Vec3::new(x[0], y[0], z),
                Vec3::new(x[1], y[0], z),
                Vec3::new(x[1], y[1], z),
                Vec3::new(x[0], y[1], z),
            ],
            edges: vec![(0, 1), (1, 2), (2, 3), (3, 0)],
        }
    }

    /// The largest distance of a vertex from the origin (a length scale).
    fn reach(&self) -> f64 {
        self.vertices.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }
}

/// Where a pair of cables crosses within a region.
#[derive(Debug, Clone, PartialEq)]
pub enum Crossing {
    /// nowhere in the region
    Nowhere,
    /// at every position (a degenerate pair: the same attachment point, or
    /// the lines coplanar everywhere and meeting at one fraction t = s)
    Everywhere,
    /// on the convex pieces listed (each a polygon, segment or point of the
    /// crossing plane, or of the collinearity line), design unit
    At(Vec<Vec<Vec3>>),
}

impl Crossing {
    /// True unless nowhere.
    pub fn somewhere(&self) -> bool {
        !matches!(self, Crossing::Nowhere)
    }
}

/// The geometry of one pair, as the derivation above names it.
#[derive(Debug, Clone, Copy)]
struct PairGeometry {
    u: Vec3,
    v: Vec3,
    c: Vec3,
    n: Vec3,
}

impl PairGeometry {
    fn of(design: &Design, i: usize, j: usize) -> Self {
        let (a, b) = (design.a(), design.b());
        let (u, v, c) = (a[i] - b[i], a[j] - b[j], b[j] - b[i]);
        PairGeometry {
            u,
            v,
            c,
            n: c.cross(&(u - v)),
        }
    }
}

/// Which case of the derivation a pair is.
enum Case {
    /// one attachment point for both: they touch there at every pose
    Shared,
    /// n = 0
    Degenerate,
    /// n != 0: the crossing plane and its cones
    General,
}

impl PairGeometry {
    /// The case, with the length scale of its tolerances.
    fn case(&self, design: &Design, region: &Region) -> (Case, f64) {
        let scale = design.scale().max(region.reach());
        let case = if self.c.norm() <= 1e-12 * scale {
            Case::Shared
        } else if self.n.norm() <= DEGENERATE * self.c.norm() * (self.u - self.v).norm().max(scale) {
            // (u - v of one parallelogram is rounding noise: measured
            // against the size, not against itself)
            Case::Degenerate
        } else {
            Case::General
        };
        (case, scale)
    }
}

/// Where cables i and j cross within `region`.
pub fn pair_crossing(design: &Design, i: usize, j: usize, region: &Region) -> Crossing {
    let g = PairGeometry::of(design, i, j);
    let scale = match g.case(design, region) {
        (Case::Shared, _) => return Crossing::Everywhere,
        (Case::Degenerate, scale) => return degenerate(&g, region, scale),
        (Case::General, scale) => scale,
    };
    let pieces: Vec<Vec<Vec3>> = cone_pieces(&g, region, scale)
        .iter()
        .filter(|p| !p.is_empty())
        .map(|p| p.points().to_vec())
        .collect();
    if pieces.is_empty() {
        Crossing::Nowhere
    } else {
        Crossing::At(pieces)
    }
}

/// Whether cables i and j cross somewhere in `region`: [`pair_crossing`]
/// without its pieces, allocation-free (the optimiser runs it for every
/// pair of every design it evaluates).
pub fn pair_crosses(design: &Design, i: usize, j: usize, region: &Region) -> bool {
    let g = PairGeometry::of(design, i, j);
    match g.case(design, region) {
        (Case::Shared, _) => true,
        (Case::Degenerate, scale) => degenerate(&g, region, scale).somewhere(),
        (Case::General, scale) => cone_pieces(&g, region, scale).iter().any(|p| !p.is_empty()),
    }
}

/// The pairs that cross somewhere in `region`, as a bit mask over
/// [`CABLE_PAIRS`] (bit k: pair k); allocation-free.
pub fn crossing_mask(design: &Design, region: &Region) -> u16 {
    let mut mask = 0;
    for (k, &(i, j)) in CABLE_PAIRS.iter().enumerate() {
        if pair_crosses(design, i, j, region) {
            mask |= 1 << k;
        }
    }
    mask
}

/// The pairs of a mask of [`crossing_mask`], in [`CABLE_PAIRS`] order.
pub fn pairs_of(mask: u16) -> Vec<(usize, usize)> {
    (0..CABLE_PAIRS.len())
        .filter(|k| mask & (1 << k) != 0)
        .map(|k| CABLE_PAIRS[k])
        .collect()
}

/// The general case (n != 0): the region's section by the crossing plane,
/// clipped by each of the two cones.
fn cone_pieces(g: &PairGeometry, region: &Region, scale: f64) -> [Poly; 2] {
    // a region wholly on one side of the crossing plane has no section
    let offset = g.n.dot(&g.u);
    let tol = 1e-9 * scale * g.n.norm();
    let (mut below, mut above) = (false, false);
    for x in &region.vertices {
        let f = g.n.dot(x) - offset;
        below |= f <= tol;
        above |= f >= -tol;
    }
    if !(below && above) {
        return [Poly::new(), Poly::new()];
    }
    let w = g.u - g.v;
    let cones = [(g.u - g.c, -g.c, w - g.c), (g.v + g.c, g.c, -w + g.c)];
    // a cone's half-planes are the plane's sections of half-spaces: a
    // region wholly outside one of them (by more than rounding) misses the
    // cone, and needs no section (the common case, and the costly part)
    let reaches = |&(apex, g1, g2): &(Vec3, Vec3, Vec3)| {
        cone_sides(g.n, apex, g1, g2).iter().all(|h| {
            let tol = 1e-9 * scale * h.edge.norm() * h.n.norm();
            region.vertices.iter().any(|x| h.at(x) >= -tol)
        })
    };
    let reach = [reaches(&cones[0]), reaches(&cones[1])];
    if !reach[0] && !reach[1] {
        return [Poly::new(), Poly::new()];
    }
    let section = section(region, &g.n, offset, scale);
    if section.is_empty() {
        return [Poly::new(), Poly::new()];
    }
    let piece = |k: usize| {
        let (apex, g1, g2) = cones[k];
        if reach[k] {
            clip_to_cone(&section, &g.n, apex, g1, g2)
        } else {
            Poly::new()
        }
    };
    [piece(0), piece(1)]
}

/// The pairs (0-based, i < j) that cross somewhere in `region`, in
/// [`CABLE_PAIRS`] order.
pub fn crossing_pairs(design: &Design, region: &Region) -> Vec<(usize, usize)> {
    pairs_of(crossing_mask(design, region))
}

/// n = 0: u - v = kappa c. They meet at t = s = 1 / kappa at every pose when
/// kappa >= 1; otherwise only on the line p = u + gamma c, where both cables
/// lie along c and meet when their 1-D extents overlap.
fn degenerate(g: &PairGeometry, region: &Region, scale: f64) -> Crossing {
    let cc = g.c.dot(&g.c);
    let kappa = (g.u - g.v).dot(&g.c) / cc;
    if kappa >= 1.0 - DEGENERATE {
        return Crossing::Everywhere;
    }
    // the line u + gamma c within the region (one interval of gamma)
    let Some((g0, g1)) = line_interval(region, &g.u, &g.c, scale) else {
        return Crossing::Nowhere;
    };
    // overlap of [min(0, -gamma), max(0, -gamma)] and
    // [min(1, 1 - kappa - gamma), max(1, 1 - kappa - gamma)] (units of |c|):
    // min(hi) - max(lo) is concave in gamma, so its largest value over
    // [g0, g1] is at an end or a breakpoint (gamma = 0 or -kappa)
    let overlap = |gamma: f64| {
        let (lo_i, hi_i) = ((-gamma).min(0.0), (-gamma).max(0.0));
        let e = 1.0 - kappa - gamma;
        let (lo_j, hi_j) = (e.min(1.0), e.max(1.0));
        hi_i.min(hi_j) - lo_i.max(lo_j)
    };
    let mut at = Vec::new();
    for gamma in [g0, g1, 0.0, -kappa] {
        if gamma >= g0 && gamma <= g1 && overlap(gamma) >= 0.0 {
            at.push(g.u + g.c * gamma);
        }
    }
    if at.is_empty() {
        Crossing::Nowhere
    } else {
        Crossing::At(vec![at])
    }
}

/// The interval of gamma where u + gamma c lies in the region (None when the
/// line misses it). The region's points are affine combinations of its
/// vertices; for the axis-aligned regions used here its hull is the box of
/// its vertices intersected with its own affine span, so the interval is the
/// box's (slab method), kept when the line lies in the span.
fn line_interval(region: &Region, u: &Vec3, c: &Vec3, scale: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
    for v in &region.vertices {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let tol = 1e-12 * scale;
    let (mut g0, mut g1) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..3 {
        if c[k] == 0.0 {
            if u[k] < lo[k] - tol || u[k] > hi[k] + tol {
                return None;
            }
        } else {
            let (a, b) = ((lo[k] - u[k]) / c[k], (hi[k] - u[k]) / c[k]);
            g0 = g0.max(a.min(b));
            g1 = g1.min(a.max(b));
        }
    }
    (g0 <= g1).then_some((g0, g1))
}

/// The section of a convex region by the plane n.x = offset: the points
/// where its edges cross the plane (both ends of an edge in it), ordered
/// around their centroid; empty when the plane misses the region.
fn section(region: &Region, n: &Vec3, offset: f64, scale: f64) -> Poly {
    let mut points = Poly::new();
    let add = |p: Vec3, points: &mut Poly| {
        if !points.points().iter().any(|q| (q - p).norm() <= 1e-12 * scale) {
            points.push(p);
        }
    };
    let side = |k: usize| n.dot(&region.vertices[k]) - offset;
    for &(a, b) in &region.edges {
        let (fa, fb) = (side(a), side(b));
        let (pa, pb) = (region.vertices[a], region.vertices[b]);
        if fa == 0.0 {
            add(pa, &mut points);
        }
        if fb == 0.0 {
            add(pb, &mut points);
        }
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            add(pa + (pb - pa) * (fa / (fa - fb)), &mut points);
        }
    }
    order_in_plane(points, n)
}

/// Points of one plane (normal n) in order around their centroid.
fn order_in_plane(mut points: Poly, n: &Vec3) -> Poly {
    if points.len < 3 {
        return points;
    }
    let centre = points.points().iter().sum::<Vec3>() / points.len as f64;
    let e1 = if n.x.abs() < 0.9 * n.norm() {
        n.cross(&Vec3::x()).normalize()
    } else {
        n.cross(&Vec3::y()).normalize()
    };
    let e2 = n.normalize().cross(&e1);
    let angle = |p: &Vec3| {
        let d = p - centre;
        d.dot(&e2).atan2(d.dot(&e1))
    };
    points.pts[..points.len].sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    points
}

/// The two half-planes of the closed cone apex + alpha g1 + beta g2,
/// alpha, beta >= 0 (g1, g2 independent, in the plane with normal n): affine
/// functions, both >= 0 exactly on the cone. x is on g2's side of the line
/// apex + R g1 when ((x - apex) x g1).n has the sign of (g2 x g1).n, and
/// likewise for the other edge.
fn cone_sides(n: Vec3, apex: Vec3, g1: Vec3, g2: Vec3) -> [Side; 2] {
    [
        Side {
            apex,
            edge: g1,
            n: n * g2.cross(&g1).dot(&n).signum(),
        },
        Side {
            apex,
            edge: g2,
            n: n * g1.cross(&g2).dot(&n).signum(),
        },
    ]
}

/// One half-plane of a cone: ((x - apex) x edge).n >= 0.
#[derive(Debug, Clone, Copy)]
struct Side {
    apex: Vec3,
    edge: Vec3,
    n: Vec3,
}

impl Side {
    fn at(&self, x: &Vec3) -> f64 {
        (x - self.apex).cross(&self.edge).dot(&self.n)
    }
}

/// The part of the convex polygon `poly` (points of the plane with normal
/// n) inside the cone of [`cone_sides`]: clipped by its two half-planes
/// (Sutherland-Hodgman; polygons of one or two points are clipped as such).
fn clip_to_cone(poly: &Poly, n: &Vec3, apex: Vec3, g1: Vec3, g2: Vec3) -> Poly {
    let [h1, h2] = cone_sides(*n, apex, g1, g2);
    let once = clip(poly, &|x| h1.at(x));
    clip(&once, &|x| h2.at(x))
}

/// The signed distance of position p from the crossing plane of cables i
/// and j, where the foot of p on that plane is a crossing position (in one
/// of the two cones); None elsewhere, and for a degenerate pair (no plane).
/// Its zero level is the pair's crossing locus on a surface through p (a
/// map's slice draws it).
pub fn crossing_offset(design: &Design, i: usize, j: usize, p: &Vec3) -> Option<f64> {
    let g = PairGeometry::of(design, i, j);
    let region = Region::segment(*p, *p);
    if !matches!(g.case(design, &region).0, Case::General) {
        return None;
    }
    let norm = g.n.norm();
    let offset = (g.n.dot(p) - g.n.dot(&g.u)) / norm;
    let foot = p - g.n * (offset / norm);
    let w = g.u - g.v;
    let inside = |apex: Vec3, g1: Vec3, g2: Vec3| cone_sides(g.n, apex, g1, g2).iter().all(|h| h.at(&foot) >= 0.0);
    (inside(g.u - g.c, -g.c, w - g.c) || inside(g.v + g.c, g.c, -w + g.c)).then_some(offset)
}

/// The part of a convex polygon where the affine function h >= 0.
fn clip(poly: &Poly, h: &dyn Fn(&Vec3) -> f64) -> Poly {
    let pts = poly.points();
    let mut out = Poly::new();
    let m = pts.len();
    if m == 1 {
        if h(&pts[0]) >= 0.0 {
            out.push(pts[0]);
        }
        return out;
    }
    // a segment is a polygon of two points: its edge is walked both ways
    for k in 0..m {
        let (p, q) = (pts[k], pts[(k + 1) % m]);
        let (hp, hq) = (h(&p), h(&q));
        if hp >= 0.0 && out.points().last() != Some(&p) {
            out.push(p);
        }
        if (hp < 0.0 && hq > 0.0) || (hp > 0.0 && hq < 0.0) {
            let x = p + (q - p) * (hp / (hp - hq));
            if out.points().last() != Some(&x) {
                out.push(x);
            }
        }
    }
    // the walk back along a segment repeats its first point
    if out.len > 1 && out.pts[0] == out.pts[out.len - 1] {
        out.len -= 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::interference::cable_distance;

    #[test]
    fn a_box_has_eight_vertices_and_twelve_edges() {
        let r = Region::cuboid(Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!((r.vertices.len(), r.edges.len()), (8, 12));
        for &(a, b) in &r.edges {
            // each edge moves along one axis
            let d = r.vertices[b] - r.vertices[a];
            assert_eq!(d.iter().filter(|x| **x != 0.0).count(), 1);
        }
    }

    /// A plane through a box: the section is a convex polygon of the plane.
    #[test]
    fn sections_lie_in_the_plane_and_in_the_box() {
        let r = Region::cuboid(Vec3::repeat(-1.0), Vec3::repeat(1.0));
        let n = Vec3::new(0.3, -0.5, 0.8);
        let s = section(&r, &n, 0.2, 1.0);
        assert!(s.len >= 3 && s.len <= 6, "{s:?}");
        for p in s.points() {
            assert!((n.dot(p) - 0.2).abs() < 1e-12);
            assert!(p.iter().all(|x| x.abs() <= 1.0 + 1e-12));
        }
        assert!(section(&r, &n, 5.0, 1.0).is_empty());
        // a plane through one corner only
        let corner = section(&r, &Vec3::new(1.0, 1.0, 1.0), 3.0, 1.0);
        assert_eq!(corner.points(), [Vec3::repeat(1.0)]);
    }

    /// Every crossing piece found is a crossing: at its points the two
    /// cables are (to rounding) at distance 0.
    #[test]
    fn crossing_pieces_are_crossings() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let r = Region::cuboid(Vec3::new(-2.0, -2.0, -3.0), Vec3::new(2.0, 2.0, 1.0));
        let mut found = 0;
        for &(i, j) in &CABLE_PAIRS {
            if let Crossing::At(pieces) = pair_crossing(&d, i, j, &r) {
                for piece in pieces {
                    for p in &piece {
                        found += 1;
                        let dist = cable_distance(&d, p, i, j);
                        assert!(dist <= 1e-9 * d.scale(), "cables {i} {j} at {p:?}: {dist}");
                    }
                }
            }
        }
        assert!(found > 0, "a box this large holds crossings of this design");
    }
}
