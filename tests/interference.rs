//! Cable-cable interference (issue 16) through the library: the exact
//! whole-region crossing check against the paper-free geometry of the
//! tangential symmetric family, against a dense independent search of each
//! pair's distance over a box, and on a crossing that lies between the
//! points of a grid.

mod common;
use common::{grid_points, symmetric_points};

use cspr::defaults::Tolerances;
use cspr::design::{Design, Vec3};
use cspr::pose::interference::{cable_distance, segment_distance, CABLE_PAIRS};
use cspr::spec::Unit;
use cspr::workspace::interference::{crossing_pairs, pair_crossing, Crossing, Region};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

fn design(a: [Vec3; 6], b: [Vec3; 6], unit: Unit) -> Design {
    Design::new("test", unit, a, b, 1.2, 9.81, Tolerances::default()).unwrap()
}

/// With tangential segments and every exit and attachment point in two
/// horizontal planes, b_1 - b_4 and a_1 - a_4 are antiparallel: cables 1 and
/// 4 (and 2-5, 3-6) are the diagonals of a trapezoid at every pose and meet
/// at the fraction t = r / (R sqrt 3) of both, whatever the position.
#[test]
fn tangential_symmetric_cables_cross_at_every_pose() {
    let (radius, r) = (1652.3, 150.0);
    let (a, b) = symmetric_points(radius, 0.0, 90.0, r, 0.0);
    let d = design(a, b, Unit::Mm);
    let task = Region::cuboid(Vec3::new(-250.0, -250.0, -1300.0), Vec3::new(250.0, 250.0, -500.0));
    let crossing = crossing_pairs(&d, &task);
    assert_eq!(crossing, vec![(0, 3), (1, 4), (2, 5)], "cables 1-4, 2-5, 3-6 (1-based)");
    for &(i, j) in &crossing {
        assert_eq!(pair_crossing(&d, i, j, &task), Crossing::Everywhere);
    }
    let t_star = r / (radius * 3f64.sqrt());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    for _ in 0..50 {
        let p = Vec3::new(
            rng.random_range(-250.0..250.0),
            rng.random_range(-250.0..250.0),
            rng.random_range(-1300.0..-500.0),
        );
        for &(i, j) in &crossing {
            let (s, t, dist) = segment_distance(&(p + b[i]), &a[i], &(p + b[j]), &a[j]);
            assert!(dist <= 1e-9 * radius, "{i}-{j} at {p:?}: {dist}");
            assert!(
                (s - t_star).abs() < 1e-9 && (t - t_star).abs() < 1e-9,
                "{s}, {t} vs {t_star}"
            );
        }
    }
    // 30 deg off tangential (the published prototype's layout): no pair
    // crosses in the box
    let (a, b) = symmetric_points(radius, 0.0, 90.0, r, 30.0);
    assert_eq!(crossing_pairs(&design(a, b, Unit::Mm), &task), vec![]);
}

/// The smallest distance of cables i and j over the box, by an independent
/// search: a 15^3 grid, then a pattern search from the 12 best points (the
/// distance is continuous in p; where the cables cross it falls to 0).
fn searched_minimum(d: &Design, i: usize, j: usize, lo: Vec3, hi: Vec3) -> (f64, Vec3) {
    let n = 15;
    let pts = grid_points(lo.into(), hi.into(), [n, n, n]);
    let mut scored: Vec<(f64, Vec3)> = pts.iter().map(|p| (cable_distance(d, p, i, j), *p)).collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let clamp = |p: Vec3| p.sup(&lo).inf(&hi);
    scored
        .iter()
        .take(12)
        .map(|&(mut best, mut p)| {
            let mut h = (hi - lo) / (n - 1) as f64;
            let axes = [Vec3::x(), Vec3::y(), Vec3::z()];
            for _ in 0..20_000 {
                if h.norm() <= 1e-13 * d.scale() {
                    break;
                }
                let mut moved = false;
                for e in axes {
                    for sign in [1.0, -1.0] {
                        let q = clamp(p + e.component_mul(&h) * sign);
                        let v = cable_distance(d, &q, i, j);
                        if v < best {
                            (best, p, moved) = (v, q, true);
                        }
                    }
                }
                if !moved {
                    h *= 0.5;
                }
            }
            (best, p)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

/// Every pair of several general (non-midpoint, asymmetric) designs: the
/// exact check says a pair crosses in the box exactly when an independent
/// search finds the pair's distance falling to 0 there.
#[test]
fn the_exact_check_agrees_with_a_dense_search() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut crossing_seen = 0;
    let mut clear_seen = 0;
    for case in 0..6 {
        // a frame of three pairs around the z axis, each with its own
        // height, segment direction and length; P off every segment's middle
        let mut a = [Vec3::zeros(); 6];
        let mut b = [Vec3::zeros(); 6];
        for k in 0..3 {
            let th = (90.0 + 120.0 * k as f64 + rng.random_range(-20.0..20.0)).to_radians();
            let anchor = Vec3::new(th.cos(), th.sin(), rng.random_range(-0.2..0.2)) * rng.random_range(0.8..1.3);
            let az = rng.random_range(0.0..360.0f64).to_radians();
            let el = rng.random_range(-40.0..40.0f64).to_radians();
            let u = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * rng.random_range(0.05..0.4);
            let offset = Vec3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
            );
            b[2 * k] = offset + u;
            b[2 * k + 1] = offset - u;
            a[2 * k] = anchor + b[2 * k];
            a[2 * k + 1] = anchor + b[2 * k + 1];
        }
        let d = design(a, b, Unit::M);
        let (lo, hi) = (Vec3::new(-0.6, -0.6, -1.8), Vec3::new(0.6, 0.6, -0.2));
        let region = Region::cuboid(lo, hi);
        let results: Vec<(usize, usize, bool, f64, Vec3)> = CABLE_PAIRS
            .par_iter()
            .map(|&(i, j)| {
                let exact = pair_crossing(&d, i, j, &region).somewhere();
                let (m, at) = searched_minimum(&d, i, j, lo, hi);
                (i, j, exact, m, at)
            })
            .collect();
        for (i, j, exact, m, at) in results {
            if exact {
                crossing_seen += 1;
                assert!(
                    m <= 1e-7 * d.scale(),
                    "case {case}: {i}-{j} cross by the exact check, searched {m:e}"
                );
            } else {
                clear_seen += 1;
                assert!(
                    m > 1e-7 * d.scale(),
                    "case {case}: {i}-{j} meet at {at:?} (distance {m:e}) where the exact check sees none"
                );
            }
        }
    }
    assert!(
        crossing_seen >= 3 && clear_seen >= 30,
        "{crossing_seen} crossing, {clear_seen} clear"
    );
}

/// A crossing that no grid point sees: a small box around a point where two
/// cables cross, whose 9^3 grid points all keep the two apart (the crossing
/// set is a plane region between the grid's points). The exact check finds
/// it; the grid's smallest distance is positive.
#[test]
fn a_crossing_between_grid_points_is_found() {
    let design_file = common::manifest("tests/cases/general-m/design.json");
    let d = cspr::cli::load_design(&design_file).unwrap();
    let big = Region::cuboid(Vec3::new(-1.5, -1.5, -2.5), Vec3::new(1.5, 1.5, 0.5));
    // a point of some pair's crossing set, below the exit points
    let lowest = d.a().iter().map(|a| a.z).fold(f64::INFINITY, f64::min);
    let (i, j, centre) = CABLE_PAIRS
        .iter()
        .find_map(|&(i, j)| match pair_crossing(&d, i, j, &big) {
            Crossing::At(pieces) => pieces.iter().find_map(|piece| {
                let c = piece.iter().sum::<Vec3>() / piece.len() as f64;
                (piece.len() >= 3 && c.z < lowest - 0.3).then_some((i, j, c))
            }),
            _ => None,
        })
        .expect("the general design has a crossing below its frame");
    assert!(cable_distance(&d, &centre, i, j) < 1e-9);
    // a box of side 0.1 m whose corner nearest the crossing plane
    // n.p = n.u (n = c x (u - v), the formula) lies just off it, by
    // half the distance at which the corner's grid neighbours lie on the
    // other side: the plane cuts off a corner of the box that holds no grid
    // point, and there the cables cross
    let (a, b) = (d.a(), d.b());
    let (u, v, c) = (a[i] - b[i], a[j] - b[j], b[j] - b[i]);
    let n = c.cross(&(u - v)).normalize();
    let side = 0.1;
    let eps = 0.5 * side / 8.0 * n.abs().min();
    let corner = centre - n * eps;
    let lo = Vec3::from_fn(|k, _| if n[k] > 0.0 { corner[k] } else { corner[k] - side });
    let hi = lo + Vec3::repeat(side);
    let grid = grid_points(lo.into(), hi.into(), [9, 9, 9]);
    let least = grid
        .iter()
        .map(|p| cable_distance(&d, p, i, j))
        .fold(f64::INFINITY, f64::min);
    assert!(least > 1e-5, "a grid point lies on the crossing: {least:e}");
    let crossing = crossing_pairs(&d, &Region::cuboid(lo, hi));
    assert!(crossing.contains(&(i, j)), "{crossing:?} lacks {i}-{j}");
    // and through cspr workspace on that box and grid: not interference-free
    // although its smallest grid distance is positive
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&design_file);
    spec["workspace"] =
        serde_json::json!({"box": {"min": lo.as_slice(), "max": hi.as_slice()}, "points_per_axis": [9, 9, 9]});
    let file = common::write_json(dir.path(), "corner.json", &spec);
    let o = common::run(&["workspace".as_ref(), file.as_os_str()]);
    let r = common::parse_report(&common::text(&o.stdout));
    assert_eq!(r["interference_free"], false);
    assert!(r["crossing_cables"]
        .as_array()
        .unwrap()
        .contains(&serde_json::json!([i + 1, j + 1])));
    assert!(
        r["min_cable_distance"].as_f64().unwrap() >= least * (1.0 - 1e-9),
        "{}",
        r["min_cable_distance"]
    );
    eprintln!(
        "cables {}-{} cross inside a cell: every grid point at least {least:.3e} m apart",
        i + 1,
        j + 1
    );
}

/// `cspr workspace` and `cspr analyse` report the distance and the crossings
/// as the library computes them, and warn exactly when cables cross or
/// touch: the shipped prototype (clear), the reference case (tangential:
/// cables 1-4, 2-5, 3-6 cross at every pose), and the prototype with a cable
/// thicker than its closest approach.
#[test]
fn the_commands_report_and_warn() {
    use common::{manifest, parse_report, read_json, run, text, write_json};
    let dir = tempfile::TempDir::new().unwrap();
    let proto = manifest("designs/prototype-mm.json");
    let o = run(&["workspace".as_ref(), proto.as_os_str()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
    let r = parse_report(&text(&o.stdout));
    assert_eq!(r["interference_free"], true);
    assert_eq!(r["crossing_cables"], serde_json::json!([]));
    // the distance: the smallest over the grid points by the reference path
    let d = cspr::cli::load_design(&proto).unwrap();
    let spec = read_json(&proto);
    let points = common::spec_grid_points(&spec["workspace"], None);
    let (k, least) = points
        .iter()
        .map(|p| cspr::pose::interference::cable_clearance(&d, p))
        .enumerate()
        .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance))
        .unwrap();
    let got = r["min_cable_distance"].as_f64().unwrap();
    assert!(
        (got - least.distance).abs() <= 1e-9 * d.scale(),
        "{got} vs {}",
        least.distance
    );
    assert_eq!(r["min_cable_distance_at"], serde_json::json!(points[k].as_slice()));
    let (i, j) = least.cables;
    assert_eq!(r["min_cable_distance_cables"], serde_json::json!([i + 1, j + 1]));
    // analyse at that point: the same pair and distance
    let at = format!("--point={},{},{}", points[k].x, points[k].y, points[k].z);
    let a = parse_report(&text(
        &run(&["analyse".as_ref(), proto.as_os_str(), at.as_ref()]).stdout,
    ));
    assert_eq!(a["poses"][0]["closest_cables"], serde_json::json!([i + 1, j + 1]));
    assert!((a["poses"][0]["min_cable_distance"].as_f64().unwrap() - least.distance).abs() <= 1e-12 * d.scale());
    let csv = text(
        &run(&[
            "analyse".as_ref(),
            proto.as_os_str(),
            at.as_ref(),
            "--format=csv".as_ref(),
        ])
        .stdout,
    );
    let (head, row) = (csv.lines().next().unwrap(), csv.lines().nth(1).unwrap());
    assert!(head.ends_with(",min_cable_distance_mm,closest_cables"), "{head}");
    assert!(row.ends_with(&format!(",{}-{}", i + 1, j + 1)), "{row}");
    // thicker cables than that: they touch, and the warning says where
    let mut thick = spec.clone();
    thick["cable_diameter"] = serde_json::json!(least.distance * 1.5);
    let thick = write_json(dir.path(), "thick.json", &thick);
    let o = run(&["workspace".as_ref(), thick.as_os_str()]);
    let e = text(&o.stderr);
    assert!(
        e.contains(&format!("cables {}-{} come within", i + 1, j + 1)) && e.contains("they touch"),
        "{e}"
    );
    // the reference case: crossing everywhere, named
    let case = manifest("tests/cases/reference-m/design.json");
    let o = run(&[
        "workspace".as_ref(),
        case.as_os_str(),
        "--box=-0.3,-0.3,-1.2,0.3,0.3,-0.5".as_ref(),
        "--n=4,4,4".as_ref(),
    ]);
    let r = parse_report(&text(&o.stdout));
    assert_eq!(r["interference_free"], false);
    assert_eq!(r["crossing_cables"], serde_json::json!([[1, 4], [2, 5], [3, 6]]));
    assert!(
        r["min_cable_distance"].as_f64().unwrap() <= 1e-9,
        "{}",
        r["min_cable_distance"]
    );
    assert!(
        text(&o.stderr).contains("cables 1-4, 2-5, 3-6 cross somewhere in the box"),
        "{}",
        text(&o.stderr)
    );
    let o = run(&["analyse".as_ref(), case.as_os_str(), "--point=0.1,0,-0.9".as_ref()]);
    assert!(text(&o.stderr).contains("cables 1-4, 2-5, 3-6 cross at some of the positions analysed"));
}

/// `cspr map`'s crossing layer: the pairs that cross on the slice (the exact
/// check over its rectangle), each segment's ends on the slice, where the
/// two cables meet (distance 0), and a legend entry per pair in the plots.
#[test]
fn the_map_draws_the_crossing_loci() {
    use common::{manifest, parse_report, run, text};
    let dir = tempfile::TempDir::new().unwrap();
    let file = manifest("tests/cases/general-m/design.json");
    let d = cspr::cli::load_design(&file).unwrap();
    let plots = dir.path().join("maps");
    let o = run(&[
        "map".as_ref(),
        file.as_os_str(),
        "--z=-0.3".as_ref(),
        "--box2d=-1.5,-1.5,1.5,1.5".as_ref(),
        "--n=61,61".as_ref(),
        "--plot".as_ref(),
        plots.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let r = parse_report(&text(&o.stdout));
    let want = crossing_pairs(&d, &Region::rectangle([-1.5, 1.5], [-1.5, 1.5], -0.3));
    let got: Vec<(usize, usize)> = r["crossings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let ij = |k: usize| c["cables"][k].as_u64().unwrap() as usize - 1;
            (ij(0), ij(1))
        })
        .collect();
    assert_eq!(got, want);
    assert!(got.len() >= 2, "{got:?}");
    for (c, &(i, j)) in r["crossings"].as_array().unwrap().iter().zip(&got) {
        assert_eq!(c["everywhere"], false);
        for seg in c["segments"].as_array().unwrap() {
            for end in seg.as_array().unwrap() {
                let p = Vec3::new(end[0].as_f64().unwrap(), end[1].as_f64().unwrap(), -0.3);
                assert!(p.x.abs() <= 1.5 + 1e-12 && p.y.abs() <= 1.5 + 1e-12, "{p:?}");
                assert!(cable_distance(&d, &p, i, j) <= 1e-9, "{i}-{j} at {p:?}");
            }
        }
    }
    assert!(plots.join("sigma_r.png").exists() && plots.join("sigma_p.png").exists());
}

/// Every shipped optimisation spec's optimum, checked the way the workshop
/// would, by brute force: on a 21^3 grid of its task box, with a segment
/// distance of its own (a ternary search of a point-to-segment distance),
/// no two cables come closer than the cable diameter (they neither cross
/// nor touch), and the report says it is interference-free.
#[test]
fn every_shipped_optimum_is_free_of_interference() {
    use common::{manifest, read_json, run, text};
    let dir = tempfile::TempDir::new().unwrap();
    let mut specs: Vec<std::path::PathBuf> = std::fs::read_dir(manifest("designs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with("-opt.json"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 5, "{specs:?}");
    for spec in specs {
        let out = dir.path().join("r.json");
        let o = run(&[
            "optimise".as_ref(),
            spec.as_os_str(),
            "--no-plots".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}: {}", spec.display(), text(&o.stderr));
        let r = read_json(&out);
        assert_eq!(r["metrics"]["interference_free"], true, "{}", spec.display());
        let d = &r["design"];
        let six = |k: &str| -> Vec<Vec3> {
            d[k].as_array()
                .unwrap()
                .iter()
                .map(|p| Vec3::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()))
                .collect()
        };
        let (a, b) = (six("exit_points"), six("attachment_points"));
        let points = common::spec_grid_points(&d["workspace"], Some([21, 21, 21]));
        let least = points
            .par_iter()
            .map(|p| {
                let mut least = f64::INFINITY;
                for i in 0..6 {
                    for j in i + 1..6 {
                        least = least.min(common::segments_apart(p + b[i], a[i], p + b[j], a[j]));
                    }
                }
                least
            })
            .reduce(|| f64::INFINITY, f64::min);
        let diameter = read_json(&spec)["cable_diameter"].as_f64().unwrap();
        eprintln!(
            "{}: closest cables {least} apart on a 21^3 grid (diameter {diameter})",
            spec.display()
        );
        assert!(
            diameter > 0.0 && least >= diameter,
            "{}: cables {least} apart, diameter {diameter}",
            spec.display()
        );
    }
}

/// The platform body (issue 16, item 4): a tall box on the platform, its
/// attachment points outside it. At the centre every cable leans outwards
/// and clears the box by the distance a brute-force sampling finds (the
/// distance from a point to an axis-aligned box is written out here); far
/// off-centre the cables to the opposite side lean inwards over the box and
/// one passes through it: caught, clearance 0. With the body's bottom
/// corners at the attachment points, a cable leaving outwards clears it and
/// one leaning inwards enters it.
#[test]
fn a_cable_leaning_over_a_tall_body_is_caught() {
    use cspr::pose::body::{body_clearance, cable_body_clearance, PlatformBody};
    let (a, b) = symmetric_points(1200.0, 0.0, 90.0, 100.0, 30.0);
    let d = design(a, b, Unit::Mm);
    let (h, lo_z, hi_z) = (60.0, -20.0, 600.0);
    let corners: Vec<Vec3> = (0..8)
        .map(|k| {
            Vec3::new(
                if k & 1 == 0 { -h } else { h },
                if k & 2 == 0 { -h } else { h },
                if k & 4 == 0 { lo_z } else { hi_z },
            )
        })
        .collect();
    let body = PlatformBody::new(&corners).unwrap();
    let to_box = |x: Vec3| {
        let lo = Vec3::new(-h, -h, lo_z);
        let hi = Vec3::new(h, h, hi_z);
        (lo - x).sup(&(x - hi)).sup(&Vec3::zeros()).norm()
    };
    // the smallest distance of the cable from the box by sampling, refined
    let sampled = |p: &Vec3, i: usize| {
        let (from, to) = (b[i], a[i] - p);
        let at = |t: f64| to_box(from + (to - from) * t);
        let n: usize = 4000;
        let k = (0..=n)
            .min_by(|&x, &y| at(x as f64 / n as f64).total_cmp(&at(y as f64 / n as f64)))
            .unwrap();
        let (mut lo, mut hi) = (
            k.saturating_sub(1) as f64 / n as f64,
            ((k + 1).min(n)) as f64 / n as f64,
        );
        for _ in 0..100 {
            let (x, y) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if at(x) < at(y) {
                hi = y;
            } else {
                lo = x;
            }
        }
        at(0.5 * (lo + hi))
    };
    let centre = Vec3::new(0.0, 0.0, -900.0);
    for i in 0..6 {
        let got = cable_body_clearance(&d, &body, &centre, i);
        let want = sampled(&centre, i);
        assert!(
            want > 1.0 && (got - want).abs() <= 1e-6 * 1200.0,
            "cable {}: {got} vs {want}",
            i + 1
        );
    }
    let mut caught = 0;
    for x in [-700.0, 700.0] {
        for y in [-600.0, 0.0, 600.0] {
            let p = Vec3::new(x, y, -700.0);
            for i in 0..6 {
                let (got, want) = (cable_body_clearance(&d, &body, &p, i), sampled(&p, i));
                assert!(
                    (got - want).abs() <= 1e-6 * 1200.0,
                    "cable {} at {p:?}: {got} vs {want}",
                    i + 1
                );
                caught += (want == 0.0) as usize;
            }
            let c = body_clearance(&d, &body, &p);
            assert_eq!(
                c.distance,
                (0..6)
                    .map(|i| cable_body_clearance(&d, &body, &p, i))
                    .fold(f64::INFINITY, f64::min)
            );
        }
    }
    assert!(caught > 0, "no cable passes through the box off-centre");
    // attached on the surface: the body's bottom corners are the attachment
    // points (a hexagonal prism standing on the platform's plane)
    let mut prism: Vec<Vec3> = b.to_vec();
    prism.extend(b.iter().map(|v| v + Vec3::new(0.0, 0.0, 80.0)));
    let body = PlatformBody::new(&prism).unwrap();
    // both cables of a pair run towards its exit point A*_k: the one attached
    // on the near side leaves outwards and clears the prism (its distance
    // from the faces not through B_i: the far side's top edges), the one on
    // the far side crosses over the platform and, rising 0.75 per unit on
    // its way, passes through the 80 mm prism
    for (i, bi) in b.iter().enumerate() {
        let towards = (d.a_star()[i / 2] - centre).xy();
        let near = bi.xy().dot(&towards) > 0.0;
        let c = cable_body_clearance(&d, &body, &centre, i);
        assert_eq!(c > 0.0, near, "cable {} at the centre: {c}", i + 1);
        if near {
            // the nearest face not through B_i is at least the prism's far
            // edge away, no farther than its farthest point
            assert!(c <= 2.0 * 100.0 + 80.0, "{c}");
        }
    }
}

/// The corners of an axis-aligned box, relative to P.
fn box_corners(h: f64, lo_z: f64, hi_z: f64) -> Vec<[f64; 3]> {
    (0..8)
        .map(|k| {
            [
                if k & 1 == 0 { -h } else { h },
                if k & 2 == 0 { -h } else { h },
                if k & 4 == 0 { lo_z } else { hi_z },
            ]
        })
        .collect()
}

/// `platform_body` through `cspr workspace` and `cspr analyse`: the grid's
/// smallest clearance and its point and cable against the library's pose
/// function at every grid point, the same at that pose through analyse
/// (JSON and CSV), a warning when a cable enters a wider body, and specs
/// that misuse the section rejected with the field named.
#[test]
fn the_platform_body_through_the_commands() {
    use common::{manifest, parse_report, read_json, run, text, write_json};
    use cspr::pose::body::{body_clearance, PlatformBody};
    let dir = tempfile::TempDir::new().unwrap();
    let proto = manifest("designs/prototype-mm.json");
    let mut spec = read_json(&proto);
    // a box on the platform, 60 x 60 x 30 mm, over the central part of the
    // box (towards its edges the cables run flat enough to pass through it)
    spec["workspace"] = serde_json::json!({
        "box": {"min": [-250.0, -250.0, -1300.0], "max": [250.0, 250.0, -500.0]},
        "points_per_axis": [6, 6, 6]
    });
    spec["platform_body"] = serde_json::json!({"vertices": box_corners(30.0, 0.0, 30.0)});
    let file = write_json(dir.path(), "mast.json", &spec);
    let o = run(&["workspace".as_ref(), file.as_os_str()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
    let r = parse_report(&text(&o.stdout));
    let d = cspr::cli::load_design(&proto).unwrap();
    let corners: Vec<Vec3> = box_corners(30.0, 0.0, 30.0).iter().map(|c| Vec3::from(*c)).collect();
    let body = PlatformBody::new(&corners).unwrap();
    let points = common::spec_grid_points(&spec["workspace"], None);
    let (k, least) = points
        .iter()
        .map(|p| body_clearance(&d, &body, p))
        .enumerate()
        .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance))
        .unwrap();
    assert!(least.distance > 0.0);
    assert_eq!(r["min_body_clearance"].as_f64().unwrap(), least.distance);
    assert_eq!(r["min_body_clearance_at"], serde_json::json!(points[k].as_slice()));
    assert_eq!(r["min_body_clearance_cable"], least.cable + 1);
    // without a body the keys are absent
    spec["platform_body"].take();
    let plain = write_json(dir.path(), "plain.json", &spec);
    let plain = parse_report(&text(&run(&["workspace".as_ref(), plain.as_os_str()]).stdout));
    assert!(plain.get("min_body_clearance").is_none());
    // analyse at that point
    let at = format!("--point={},{},{}", points[k].x, points[k].y, points[k].z);
    let a = parse_report(&text(&run(&["analyse".as_ref(), file.as_os_str(), at.as_ref()]).stdout));
    assert_eq!(a["poses"][0]["body_clearance"].as_f64().unwrap(), least.distance);
    assert_eq!(a["poses"][0]["body_clearance_cable"], least.cable + 1);
    let csv = text(
        &run(&[
            "analyse".as_ref(),
            file.as_os_str(),
            at.as_ref(),
            "--format=csv".as_ref(),
        ])
        .stdout,
    );
    let (head, row) = (csv.lines().next().unwrap(), csv.lines().nth(1).unwrap());
    assert!(
        head.ends_with(",closest_cables,body_clearance_mm,body_clearance_cable"),
        "{head}"
    );
    assert!(row.ends_with(&format!(",{}", least.cable + 1)), "{row}");
    // a body wider than the platform's attachment circle: the cables start
    // inside it and leave through its top, at every pose
    spec["platform_body"] = serde_json::json!({"vertices": box_corners(95.0, -10.0, 300.0)});
    let wide = write_json(dir.path(), "wide.json", &spec);
    let o = run(&["workspace".as_ref(), wide.as_os_str()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let r = parse_report(&text(&o.stdout));
    assert_eq!(r["min_body_clearance"].as_f64().unwrap(), 0.0);
    assert!(
        text(&o.stderr).contains("passes through the platform body at"),
        "{}",
        text(&o.stderr)
    );
    let o = run(&["analyse".as_ref(), wide.as_os_str(), "--point=0,0,-900".as_ref()]);
    assert!(
        text(&o.stderr).contains("passes through the platform body"),
        "{}",
        text(&o.stderr)
    );
    // misuse: a flat body, too few corners, a bad coordinate
    for (vertices, needle) in [
        (serde_json::json!(box_corners(30.0, 0.0, 0.0)), "platform_body.vertices"),
        (serde_json::json!([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), "3 vertices"),
        (
            serde_json::json!([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, "x"]]),
            "platform_body",
        ),
    ] {
        spec["platform_body"] = serde_json::json!({ "vertices": vertices });
        let bad = write_json(dir.path(), "bad.json", &spec);
        let o = run(&["workspace".as_ref(), bad.as_os_str()]);
        assert_eq!(o.status.code(), Some(1), "{needle}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(needle), "{needle}: {}", text(&o.stderr));
    }
}

/// The optimiser keeps the cables out of the body: the shipped default
/// spec with a 120 x 120 x 60 mm box on the platform, which its initial
/// design's cables enter. The optimum's `body_clearance` row holds, and its
/// value is the smallest clearance over the task grid by the library's
/// pose function; the initial design's row fails. A bound without a body is
/// refused.
#[test]
fn the_optimiser_keeps_the_cables_out_of_the_body() {
    use common::{manifest, parse_report, read_json, run, text, write_json};
    use cspr::pose::body::{body_clearance, PlatformBody};
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["workspace"]["points_per_axis"] = serde_json::json!([5, 5, 5]);
    spec["optimiser"]["starts"] = serde_json::json!(2);
    let corners = box_corners(60.0, 0.0, 60.0);
    spec["platform_body"] = serde_json::json!({ "vertices": corners });
    let file = write_json(dir.path(), "body.json", &spec);
    let out = dir.path().join("r.json");
    let o = run(&["optimise".as_ref(), file.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let r = parse_report(&std::fs::read_to_string(&out).unwrap());
    let row = &r["constraints"]["body_clearance"];
    assert_eq!(row["holds"], true, "{row:#}");
    assert_eq!(row["bound"].as_f64().unwrap(), 1.0, "half the 2 mm cable diameter");
    assert_eq!(r["initial_constraints"]["body_clearance"]["holds"], false);
    assert_eq!(r["feasible"], true);
    let d = cspr::cli::load_design(&write_json(dir.path(), "optimum.json", &r["design"])).unwrap();
    let body = PlatformBody::new(&corners.iter().map(|c| Vec3::from(*c)).collect::<Vec<_>>()).unwrap();
    let points = common::spec_grid_points(&spec["workspace"], Some([5, 5, 5]));
    let least = points
        .iter()
        .map(|p| body_clearance(&d, &body, p).distance)
        .fold(f64::INFINITY, f64::min);
    assert!(least >= 1.0, "{least}");
    assert_eq!(row["value"].as_f64().unwrap(), least);
    assert_eq!(r["metrics"]["min_body_clearance"].as_f64().unwrap(), least);
    // the optimum's design spec carries the body
    assert_eq!(r["design"]["platform_body"]["vertices"], serde_json::json!(corners));
    // a bound with nothing to measure from
    let mut bad = read_json(&manifest("designs/prototype-mm-opt.json"));
    bad["constraints"]["min_body_clearance"] = serde_json::json!(3.0);
    let bad = write_json(dir.path(), "bad.json", &bad);
    let o = run(&["optimise".as_ref(), bad.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("constraints.min_body_clearance") && text(&o.stderr).contains("platform_body"),
        "{}",
        text(&o.stderr)
    );
}
