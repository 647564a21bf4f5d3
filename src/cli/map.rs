//! `cspr map`: sigma_r, sigma_p, the tension margin and the smallest cable
//! distance on a horizontal slice ([`crate::workspace::map`]), optionally
//! as four PNG images.

use std::path::PathBuf;

use clap::Args;

use super::{counts, design_of, file, CliError, Outputs};
use crate::design::{Design, Vec3};
use crate::spec::{coordinate_flag, DesignSpec, SpecError, COMMAND_LINE};

/// The arguments of `cspr map`.
#[derive(Debug, Args)]
pub(super) struct MapArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// Height of the slice, design unit.
    #[arg(long, allow_hyphen_values = true)]
    z: f64,
    /// xmin,ymin,xmax,ymax (default: the spec's workspace box, else the exit
    /// points' extent).
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", allow_hyphen_values = true)]
    box2d: Option<String>,
    /// Samples nx,ny (2 to 2000 each).
    #[arg(long, value_name = "NX,NY", default_value = "161,161", allow_hyphen_values = true)]
    n: String,
    /// Write the JSON here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write sigma_r.png, sigma_p.png, tension_margin.png and
    /// cable_distance.png into this folder (hatched outside the static
    /// equilibrium workspace).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// The slice of `cspr map`: `--box2d` over the spec's workspace box over the
/// exit points' extent, and `--n`, in one step: x range, y range, samples.
#[allow(clippy::type_complexity)]
fn resolve_slice(
    from_spec: Option<crate::workspace::grid::Grid>,
    design: &Design,
    box2d: Option<&str>,
    n_text: &str,
    origin: &str,
) -> Result<((f64, f64), (f64, f64), (usize, usize)), CliError> {
    let (x, y) = match (box2d, from_spec) {
        (Some(b), _) => {
            let v = crate::spec::parse_coordinates::<4>(b, "--box2d", "xmin,ymin,xmax,ymax")?;
            if v[0] >= v[2] || v[1] >= v[3] {
                return Err(SpecError::invalid(
                    COMMAND_LINE,
                    "--box2d",
                    format!("'{b}': expected xmin < xmax and ymin < ymax"),
                )
                .into());
            }
            ((v[0], v[2]), (v[1], v[3]))
        }
        (None, Some(g)) => ((g.min[0], g.max[0]), (g.min[1], g.max[1])),
        (None, None) => {
            let lo = design.a().iter().fold(Vec3::repeat(f64::INFINITY), |m, a| m.inf(a));
            let hi = design.a().iter().fold(Vec3::repeat(f64::NEG_INFINITY), |m, a| m.sup(a));
            for (axis, l, h) in [("x", lo.x, hi.x), ("y", lo.y, hi.y)] {
                if h <= l {
                    return Err(CliError::Usage(format!(
                        "{origin}: no --box2d and no workspace section, and the exit points span no width in \
                         {axis} (all at {axis} = {l}): give --box2d=xmin,ymin,xmax,ymax"
                    )));
                }
            }
            ((lo.x, hi.x), (lo.y, hi.y))
        }
    };
    let n = counts(n_text, "--n")?;
    let max = crate::defaults::MAX_MAP_SAMPLES_PER_AXIS;
    if n.len() != 2 || n.iter().any(|&k| !(2..=max).contains(&k)) {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--n",
            format!("'{}': expected nx,ny, each 2 to {max}", n_text),
        )
        .into());
    }
    Ok((x, y, (n[0], n[1])))
}

/// `cspr map`: the report on stdout or --out, the images in the --plot folder.
pub(super) fn map(args: MapArgs) -> Result<(), CliError> {
    use crate::kernel::WorkspaceKernel;
    use crate::workspace::grid::Grid;
    let origin = args.design.display().to_string();
    let spec = DesignSpec::from_file(&args.design)?.validate(&origin)?;
    let design = design_of(&spec, &args.design)?;
    let req = spec.requirement;
    let z = coordinate_flag(args.z, "--z")?;
    if let Some(p) = &args.plot {
        if p.extension()
            .is_some_and(|e| ["png", "svg"].iter().any(|x| e.eq_ignore_ascii_case(x)))
        {
            return Err(CliError::Usage(format!(
                "--plot {}: map writes four images ({}) into a folder: give the folder",
                p.display(),
                crate::figures::MAP_FILES.join(", ")
            )));
        }
    }
    let mut outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    if let Some(p) = &args.plot {
        outs.push(crate::io::Output {
            flag: "--plot",
            path: p,
            target: crate::io::Target::Folder(&crate::figures::MAP_FILES),
        });
    }
    let mut outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let (x, y, n) = resolve_slice(
        spec.workspace.map(Grid::from),
        &design,
        args.box2d.as_deref(),
        &args.n,
        &origin,
    )?;
    let kernel = WorkspaceKernel::new(&design, &req);
    let m = crate::workspace::map::slice_map(&design, &kernel, z, x, y, n);
    if let Some(dir) = &args.plot {
        let bounds = crate::figures::MapBounds::default();
        outputs.put_files(&crate::figures::map_plots(dir, &design, &m, req.explicit, bounds)?)?;
    }
    let report = crate::report::MapReport::new(&design, &m, req.explicit);
    outputs.finish_json(&report, args.out.as_deref())
}
