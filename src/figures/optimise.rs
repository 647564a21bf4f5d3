//! The figures beside an optimisation report: convergence of every start,
//! the layout of the optimum over the initial design, its maps of sigma_r,
//! sigma_p, the tension margin and the smallest cable distance at the
//! bottom, middle and top of the task box and its z-profile through the box
//! centre.

use std::path::Path;

use super::MapBounds;
use crate::design::{Design, Vec3};
use crate::kernel::WorkspaceKernel;
use crate::optimise::job::Job;
use crate::optimise::solvers::StartRecord;
use crate::plot::{line_svgs_grid, line_svgs_stacked, LinePlot, OverlayStyle, PlotError, Series};
use crate::report::optimise::{MapFile, PlotFiles};
use crate::report::ProfileReport;
use crate::task::Requirement;
use crate::workspace::grid::Grid;

/// Samples per axis of the slice maps.
const MAP_SAMPLES: usize = 161;
/// Samples of the z-profile.
const PROFILE_SAMPLES: usize = 300;

const PALETTE: [(u8, u8, u8); 8] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
];

/// The names of the files [`optimise_plots`] renders into its folder: the
/// first five as before the maps at three heights, then the other maps at
/// mid-height, then every map at the bottom and at the top of the task box
/// ([`MAP_HEIGHTS`]).
pub const OPTIMISE_FILES: [&str; 15] = [
    "convergence.svg",
    "layout.svg",
    "sigma_r.png",
    "sigma_p.png",
    "profile.svg",
    "tension_margin.png",
    "cable_distance.png",
    "sigma_r_bottom.png",
    "sigma_p_bottom.png",
    "tension_margin_bottom.png",
    "cable_distance_bottom.png",
    "sigma_r_top.png",
    "sigma_p_top.png",
    "tension_margin_top.png",
    "cable_distance_top.png",
];

/// The heights of the slice maps: (name, suffix of the file names, the
/// fraction of the task box's height).
pub const MAP_HEIGHTS: [(&str, &str, f64); 3] = [("bottom", "_bottom", 0.0), ("middle", "", 0.5), ("top", "_top", 1.0)];

/// Render every figure of a job for the folder `dir`: the files' names (for
/// the report) and bytes.
pub fn optimise_plots(dir: &Path, job: &Job) -> Result<(PlotFiles, super::Rendered), PlotError> {
    let mut files = PlotFiles {
        convergence: "convergence.svg".into(),
        layout: "layout.svg".into(),
        sigma_r_map: "sigma_r.png".into(),
        sigma_p_map: "sigma_p.png".into(),
        profile: "profile.svg".into(),
        maps: Vec::new(),
    };
    let mut out = super::Rendered::new();
    for (name, svg) in [
        (
            &files.convergence,
            convergence_plot(&dir.join(&files.convergence), job)?,
        ),
        (&files.layout, layout_plot(&dir.join(&files.layout), job)?),
    ] {
        out.push((dir.join(name), svg.into_bytes()));
    }
    let c = job.objective.criteria();
    let bounds = MapBounds {
        min_tension_margin: Some(c.min_margin),
        min_cable_distance: Some(c.min_cable_distance),
    };
    let (task, maps) = task_figures(
        dir,
        &job.design,
        job.objective.grid(),
        job.objective.requirement(),
        bounds,
    )?;
    files.maps = maps;
    for (name, bytes) in task {
        out.push((name, bytes));
    }
    Ok((files, out))
}

/// The slice maps at the bottom, middle and top of the task box (with its
/// outline; [`MAP_HEIGHTS`], [`crate::figures::map_plots`]) and the
/// z-profile through its centre, as [`optimise_plots`] renders them into
/// `dir`: `sigma_r.png`, `sigma_p.png`, `tension_margin.png`,
/// `cable_distance.png` at mid-height, the same with `_bottom` and `_top`,
/// and `profile.svg`; with the list of the maps (file names relative to
/// `dir`, in the order of [`MAP_HEIGHTS`] then
/// [`crate::figures::MAP_QUANTITIES`]).
pub fn task_figures(
    dir: &Path,
    design: &Design,
    grid: &Grid,
    requirement: &Requirement,
    bounds: MapBounds,
) -> Result<(super::Rendered, Vec<MapFile>), PlotError> {
    let mut out = super::Rendered::new();
    let mut maps = Vec::new();
    let g = grid;
    let centre = |k: usize| 0.5 * (g.min[k] + g.max[k]);
    // the maps cover the task box and a quarter of its size around it
    let widen = |k: usize| {
        let h = 0.75 * (g.max[k] - g.min[k]).max(1e-9 * design.scale());
        (centre(k) - h, centre(k) + h)
    };
    let kernel = WorkspaceKernel::new(design, requirement);
    for (height, suffix, f) in MAP_HEIGHTS {
        let z = if f == 0.5 {
            centre(2)
        } else {
            g.min[2] + f * (g.max[2] - g.min[2])
        };
        let m = crate::workspace::map::slice_map(design, &kernel, z, widen(0), widen(1), (MAP_SAMPLES, MAP_SAMPLES));
        let task_box: Vec<f64> = (0..m.ny)
            .flat_map(|iy| (0..m.nx).map(move |ix| (ix, iy)))
            .map(|(ix, iy)| {
                let (x, y) = (m.coord(0, ix), m.coord(1, iy));
                (x - g.min[0]).min(g.max[0] - x).min(y - g.min[1]).min(g.max[1] - y)
            })
            .collect();
        let extra = [crate::plot::Overlay {
            label: "task box".into(),
            colour: (44, 160, 44),
            field: task_box,
            style: OverlayStyle::Dashed,
        }];
        let note = format!(" ({height} of the task box)");
        let rendered = super::map_plots_with(dir, design, &m, requirement.explicit, bounds, &extra, (suffix, &note))?;
        for q in super::MAP_QUANTITIES {
            maps.push(MapFile {
                quantity: q.into(),
                height: height.into(),
                z: m.z,
                file: format!("{q}{suffix}.png"),
            });
        }
        out.extend(rendered);
    }
    let (z0, z1) = if g.max[2] > g.min[2] {
        (g.min[2], g.max[2])
    } else {
        (g.min[2] - 0.5 * design.scale(), g.min[2] + 0.5 * design.scale())
    };
    let p = crate::workspace::profile::profile(design, centre(0), centre(1), z0, z1, PROFILE_SAMPLES);
    let path = dir.join("profile.svg");
    let svg = super::profile_plot(&path, &ProfileReport::new(design, p), design.unit())?;
    out.push((path, svg.into_bytes()));
    Ok((out, maps))
}

/// The best cost after each iteration of every start (log scale) and, below,
/// its distance to the best cost of the whole search (where the starts
/// converge and how far).
pub fn convergence_plot(path: &Path, job: &Job) -> Result<String, PlotError> {
    let o = &job.outcome;
    convergence_plot_of(
        path,
        &job.name,
        job.settings.method,
        o.evaluations,
        o.best_start,
        &o.starts,
    )
}

/// [`convergence_plot`] from the report's parts: the design name, the
/// method, the evaluations of the search, the start whose result was taken
/// and the record of every start.
pub fn convergence_plot_of(
    path: &Path,
    name: &str,
    method: crate::spec::optimise::MethodSpec,
    evaluations: u64,
    best_start: usize,
    starts: &[StartRecord],
) -> Result<String, PlotError> {
    let best = starts.iter().map(|s| s.cost).fold(f64::INFINITY, f64::min);
    let series = |gap: bool| -> Vec<Series> {
        starts
            .iter()
            .map(|s| Series {
                label: format!(
                    "start {}{}",
                    s.start,
                    if s.start == best_start { " (best)" } else { "" }
                ),
                colour: PALETTE[s.start % PALETTE.len()],
                xs: (0..s.trace.len()).map(|i| i as f64).collect(),
                ys: s.trace.iter().map(|&c| if gap { c - best } else { c }).collect(),
                style: if s.start == best_start {
                    OverlayStyle::Solid
                } else {
                    OverlayStyle::Dashed
                },
            })
            .collect()
    };
    let method = match method {
        crate::spec::optimise::MethodSpec::NelderMead => "Nelder-Mead",
        crate::spec::optimise::MethodSpec::ParticleSwarm => "particle swarm",
    };
    let cost = LinePlot {
        title: format!("{}: convergence ({method}, {} evaluations)", name, evaluations),
        x_label: "iteration".into(),
        y_label: "best cost (objective + penalty)".into(),
        series: series(false),
        log_y: true,
        equal_aspect: false,
        full_range: true,
        markers: Vec::new(),
        shading: Vec::new(),
        x_marks: Vec::new(),
        notes: Vec::new(),
    };
    let gap = LinePlot {
        title: format!("distance to the best cost found, {best:.9}"),
        x_label: "iteration".into(),
        y_label: "best cost - best of all starts".into(),
        series: series(true),
        log_y: true,
        equal_aspect: false,
        full_range: true,
        markers: Vec::new(),
        shading: Vec::new(),
        x_marks: Vec::new(),
        notes: Vec::new(),
    };
    line_svgs_stacked(path, &[cost, gap], (900, 900))
}

/// Top (x-y) and side (x-z) views: the frame triangle of the A*_k, the exit
/// points, the cables to the platform at the task box centre, the platform,
/// the task box and the installation space; the initial design dashed.
pub fn layout_plot(path: &Path, job: &Job) -> Result<String, PlotError> {
    let designs = (&job.design, &job.initial);
    layout_plot_of(
        path,
        &job.name,
        designs,
        job.objective.grid(),
        job.objective.installation(),
    )
}

/// [`layout_plot`] from its parts: the design name, the (optimum, initial)
/// designs, the task grid and the installation space (min, max corners).
pub fn layout_plot_of(
    path: &Path,
    name: &str,
    (design, initial): (&Design, &Design),
    grid: &Grid,
    installation: Option<(Vec3, Vec3)>,
) -> Result<String, PlotError> {
    let g = grid;
    let centre = Vec3::new(
        0.5 * (g.min[0] + g.max[0]),
        0.5 * (g.min[1] + g.max[1]),
        0.5 * (g.min[2] + g.max[2]),
    );
    let unit = design.unit();
    let marks = cable_marks(design, grid);
    let view = |axes: (usize, usize), title: &str| {
        let mut series = Vec::new();
        for (d, is_initial) in [(initial, true), (design, false)] {
            series.extend(design_series(d, &centre, axes, is_initial));
        }
        series.extend(marks.iter().map(|m| cable_series(design, m, axes)));
        series.push(box_series("task box", (44, 160, 44), g.min.into(), g.max.into(), axes));
        if let Some(b) = &installation {
            series.push(box_series("installation space", (127, 127, 127), b.0, b.1, axes));
        }
        let name = ["x", "y", "z"];
        LinePlot {
            title: title.into(),
            x_label: format!("{} [{unit}]", name[axes.0]),
            y_label: format!("{} [{unit}]", name[axes.1]),
            series,
            log_y: false,
            equal_aspect: true,
            full_range: false,
            markers: design
                .a()
                .iter()
                .enumerate()
                .map(|(i, a)| (a[axes.0], a[axes.1], format!("A{}", i + 1)))
                .collect(),
            shading: Vec::new(),
            x_marks: Vec::new(),
            notes: Vec::new(),
        }
    };
    let top = view((0, 1), &format!("{}: top view (initial design dashed)", name));
    let side = view((0, 2), "side view");
    line_svgs_grid(path, &[top, side], 2, (1400, 700))
}

/// Cables of the optimum drawn in a colour of their own: the closest pair
/// at the task grid point where it is closest, and every pair that crosses
/// somewhere in the task box (drawn at the box centre).
struct CableMark {
    label: String,
    colour: (u8, u8, u8),
    cables: Vec<usize>,
    at: Vec3,
}

fn cable_marks(design: &Design, grid: &Grid) -> Vec<CableMark> {
    use crate::pose::interference::cable_clearance;
    use crate::workspace::interference::{crossing_pairs, Region};
    use rayon::prelude::*;
    let closest = (0..grid.len())
        .into_par_iter()
        .map(|k| (cable_clearance(design, &grid.point(k)), k))
        .min_by(|a, b| a.0.distance.total_cmp(&b.0.distance).then(a.1.cmp(&b.1)));
    let unit = design.unit();
    let mut out = Vec::new();
    let crossing = crossing_pairs(design, &Region::cuboid(grid.min.into(), grid.max.into()));
    if !crossing.is_empty() {
        let names: Vec<String> = crossing.iter().map(|(i, j)| format!("{}-{}", i + 1, j + 1)).collect();
        let mut cables: Vec<usize> = crossing.iter().flat_map(|&(i, j)| [i, j]).collect();
        cables.sort_unstable();
        cables.dedup();
        out.push(CableMark {
            label: format!("crossing cables {} (at the box centre)", names.join(", ")),
            colour: (214, 39, 40),
            cables,
            at: Vec3::from(grid.min).lerp(&Vec3::from(grid.max), 0.5),
        });
    }
    if let Some((c, k)) = closest {
        let at = grid.point(k);
        out.push(CableMark {
            label: format!(
                "closest cables {}-{}: {} {unit} apart at ({}) {unit}",
                c.cables.0 + 1,
                c.cables.1 + 1,
                crate::plot::fmt_sig(c.distance, 4),
                at.iter()
                    .map(|&x| crate::plot::fmt_sig(x, 5))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            colour: (148, 103, 189),
            cables: vec![c.cables.0, c.cables.1],
            at,
        });
    }
    out
}

/// The marked cables in a view, each from B_i = at + b_i to a_i.
fn cable_series(d: &Design, m: &CableMark, (i, j): (usize, usize)) -> Series {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for &k in &m.cables {
        let (b, a) = (m.at + d.b()[k], d.a()[k]);
        xs.extend([b[i], a[i], f64::NAN]);
        ys.extend([b[j], a[j], f64::NAN]);
    }
    Series {
        label: m.label.clone(),
        colour: m.colour,
        xs,
        ys,
        style: OverlayStyle::Solid,
    }
}

/// Polylines of one design (NaN separates the pieces of a series).
fn design_series(d: &Design, centre: &Vec3, (i, j): (usize, usize), initial: bool) -> Vec<Series> {
    let gap = (f64::NAN, f64::NAN);
    let pt = |v: &Vec3| (v[i], v[j]);
    let style = if initial {
        OverlayStyle::Dashed
    } else {
        OverlayStyle::Solid
    };
    let (frame_c, cable_c, platform_c) = if initial {
        ((170, 170, 170), (150, 190, 225), (245, 190, 140))
    } else {
        ((60, 60, 60), (31, 119, 180), (255, 127, 14))
    };
    let tag = if initial { " (initial)" } else { "" };
    let mut frame: Vec<(f64, f64)> = (0..4).map(|k| pt(&d.a_star()[k % 3])).collect();
    frame.push(gap);
    let mut cables = Vec::new();
    for k in 0..6 {
        cables.push(pt(&d.a()[k]));
        cables.push(pt(&(centre + d.b()[k])));
        cables.push(gap);
    }
    // the attachment points around their centroid, as a closed polygon
    let mid = d.b().iter().sum::<Vec3>() / 6.0;
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&p, &q| {
        let ang = |k: usize| (d.b()[k][j] - mid[j]).atan2(d.b()[k][i] - mid[i]);
        ang(p).total_cmp(&ang(q))
    });
    let mut platform: Vec<(f64, f64)> = order.iter().map(|&k| pt(&(centre + d.b()[k]))).collect();
    platform.push(platform[0]);
    let series = |label: &str, colour, pts: Vec<(f64, f64)>| Series {
        label: format!("{label}{tag}"),
        colour,
        xs: pts.iter().map(|p| p.0).collect(),
        ys: pts.iter().map(|p| p.1).collect(),
        style,
    };
    vec![
        series("frame triangle A*", frame_c, frame),
        series("cables", cable_c, cables),
        series("platform", platform_c, platform),
    ]
}

/// The outline of a box in a view.
fn box_series(label: &str, colour: (u8, u8, u8), lo: Vec3, hi: Vec3, (i, j): (usize, usize)) -> Series {
    let pts = [
        (lo[i], lo[j]),
        (hi[i], lo[j]),
        (hi[i], hi[j]),
        (lo[i], hi[j]),
        (lo[i], lo[j]),
    ];
    Series {
        label: label.into(),
        colour,
        xs: pts.iter().map(|p| p.0).collect(),
        ys: pts.iter().map(|p| p.1).collect(),
        style: OverlayStyle::Solid,
    }
}
