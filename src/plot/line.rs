//! Line-plot panels: ranges (robust in y), axes, shaded intervals, series
//! split at gaps, vertical marks, markers, legend, title and notes.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::annotations::{draw_centred_note, draw_markers, draw_title, marker_entries};
use super::axes::{fmt_sig, linear_axis, log_axis, robust_range};
use super::colour::{rgb, DARK_GREY, GRID_GREY, MINOR_GREY};
use super::draw::{de, ipt, stroke, Sizes};
use super::geometry::{Frame, IRect, Pt};
use super::legend::{draw_legend, legend_height, LegendEntry, Swatch};
use super::text::{font, max_text_w};
use super::{LinePlot, OverlayStyle};

/// One line-plot panel in `area` (absolute coordinates), which is `k` times
/// finer than the pixels it is shown with.
pub(super) fn draw_line_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: IRect,
    plot: &LinePlot,
    k: u32,
) -> Result<(), String> {
    let k = k.max(1);
    let z = Sizes::for_panel(area.w / k, area.h / k, false).scaled(k);
    root.draw(&Rectangle::new(
        [(area.x, area.y), (area.x + area.w as i32, area.y + area.h as i32)],
        WHITE.filled(),
    ))
    .map_err(de)?;
    let ok_y = |y: f64| y.is_finite() && (!plot.log_y || y > 0.0);
    let ty = |y: f64| if plot.log_y { y.log10() } else { y };

    // ranges from the finite points (x unclipped, y robust)
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for s in &plot.series {
        for (&x, &y) in s.xs.iter().zip(&s.ys) {
            if x.is_finite() && ok_y(y) {
                xs.push(x);
                ys.push(ty(y));
            }
        }
    }
    let no_data = xs.is_empty();
    for &(mx, my, _) in &plot.markers {
        if mx.is_finite() && ok_y(my) {
            xs.push(mx);
        }
    }
    let intervals: Vec<(f64, f64)> = plot
        .shading
        .iter()
        .flat_map(|sh| sh.intervals.iter().copied())
        .collect();
    let marks = plot.x_marks.iter().map(|m| m.x);
    xs.extend(
        intervals
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .chain(marks)
            .filter(|v| v.is_finite()),
    );
    let equal = plot.equal_aspect && !plot.log_y;
    let xr = robust_range(&mut xs, 0.0, f64::INFINITY, 0.0);
    let (mut xlo, mut xhi) = xr.map_or((0.0, 1.0), |r| (r.lo, r.hi));
    if equal {
        let pad = 0.05 * (xhi - xlo);
        xlo -= pad;
        xhi += pad;
    }
    let yr = if equal || plot.full_range {
        robust_range(&mut ys, 0.0, f64::INFINITY, 0.0)
    } else {
        robust_range(&mut ys, 0.05, 1.5, 0.5)
    };
    let (mut ylo, mut yhi) = yr.map_or((0.0, 1.0), |r| (r.lo, r.hi));
    for &(mx, my, _) in &plot.markers {
        if mx.is_finite() && ok_y(my) {
            ylo = ylo.min(ty(my));
            yhi = yhi.max(ty(my));
        }
    }
    let span = yhi - ylo;
    if !yr.is_some_and(|r| r.clipped_lo) {
        ylo -= 0.05 * span;
    }
    if !yr.is_some_and(|r| r.clipped_hi) {
        yhi += 0.05 * span;
    }
    let clip_note = yr.and_then(|r| {
        let unit = |v: f64| fmt_sig(if plot.log_y { 10f64.powf(v) } else { v }, 3);
        match (r.clipped_lo, r.clipped_hi) {
            (false, false) => None,
            (false, true) => Some(format!(
                "y axis clipped above the 95th percentile (max {} off scale)",
                unit(r.max)
            )),
            (true, false) => Some(format!(
                "y axis clipped below the 5th percentile (min {} off scale)",
                unit(r.min)
            )),
            (true, true) => Some(format!(
                "y axis clipped to the 5th-95th percentile band (min {}, max {} off scale)",
                unit(r.min),
                unit(r.max)
            )),
        }
    });

    // legend entries (markers' visibility known only after drawing: reserve with "shown")
    let mut entries: Vec<LegendEntry> = plot
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| LegendEntry {
            swatch: Swatch::Line(rgb(s.colour), s.style),
            text: s.label.clone(),
        })
        .collect();
    for sh in &plot.shading {
        if sh.intervals.iter().any(|(a, b)| a.is_finite() && b.is_finite()) {
            entries.push(LegendEntry {
                swatch: Swatch::Patch(rgb(sh.colour), None),
                text: sh.label.clone(),
            });
        }
    }
    let mut mark_labels: Vec<&str> = Vec::new();
    for m in plot.x_marks.iter().filter(|m| m.x.is_finite()) {
        if !mark_labels.contains(&m.label.as_str()) {
            mark_labels.push(&m.label);
            entries.push(LegendEntry {
                swatch: Swatch::Line(rgb(m.colour), m.style),
                text: m.label.clone(),
            });
        }
    }
    let shown: Vec<bool> = plot
        .markers
        .iter()
        .map(|&(mx, my, _)| ok_y(my) && (xlo..=xhi).contains(&mx) && (ylo..=yhi).contains(&ty(my)))
        .collect();
    entries.extend(marker_entries(&plot.markers, &shown));

    // layout
    let pad = z.px(10.0);
    let notes: Vec<&String> = clip_note.iter().chain(&plot.notes).collect();
    let title_h = (z.title * 1.7).ceil() as i32 + notes.len() as i32 * (z.tick * 1.5) as i32;
    let legend_h = legend_height(root, &entries, area.w - 2 * pad as u32, &z) as i32;
    let xl = (z.tick * 1.3 + z.label * 1.6 + 10.0 * z.s).ceil() as i32;
    let top = z.px(8.0);
    let ph = area.h as i32 - title_h - top - xl - legend_h - pad;
    let mut yaxis = if plot.log_y {
        log_axis(ylo, yhi, ((ph as f64 / (45.0 * z.s)) as usize).clamp(2, 12))
    } else {
        linear_axis(ylo, yhi, ((ph as f64 / (50.0 * z.s)) as usize).clamp(2, 10))
    };
    let ylabels: Vec<String> = yaxis.ticks.iter().map(|&v| yaxis.label(v)).collect();
    let yl = max_text_w(root, &ylabels, z.tick) as i32 + (z.label * 1.3 + 14.0 * z.s).ceil() as i32;
    let x_probe = linear_axis(xlo, xhi, 8);
    let x_end_w = max_text_w(root, &[x_probe.label(xlo), x_probe.label(xhi), "-0000".into()], z.tick) as i32;
    let right_margin = x_end_w / 2 + z.px(6.0);
    let pw = area.w as i32 - 2 * pad - yl - right_margin;
    if equal && pw > 0 && ph > 0 {
        // widen the range with less length per pixel to match the other
        let (ux, uy) = ((xhi - xlo) / pw as f64, (yhi - ylo) / ph as f64);
        if ux > uy {
            let (c, h) = (0.5 * (ylo + yhi), 0.5 * ux * ph as f64);
            (ylo, yhi) = (c - h, c + h);
            yaxis = linear_axis(ylo, yhi, ((ph as f64 / (50.0 * z.s)) as usize).clamp(2, 10));
        } else {
            let (c, h) = (0.5 * (xlo + xhi), 0.5 * uy * pw as f64);
            (xlo, xhi) = (c - h, c + h);
        }
    }
    if pw < 50 || ph < 40 {
        return Err(format!(
            "panel '{}' ({} x {} px) is too small for the plot, its labels and legend",
            plot.title,
            area.w / k,
            area.h / k
        ));
    }
    let xaxis = linear_axis(xlo, xhi, ((pw as f64 / (85.0 * z.s)) as usize).clamp(2, 10));
    let gx = area.x + pad;
    let gy = area.y + title_h + top;
    let chart_area = root
        .clone()
        .shrink((gx, gy), ((yl + pw + right_margin) as u32, (ph + xl) as u32));
    let mut chart = ChartBuilder::on(&chart_area)
        .margin_right(right_margin as u32)
        .x_label_area_size(xl as u32)
        .y_label_area_size(yl as u32)
        .build_cartesian_2d(xaxis.clone(), yaxis.clone())
        .map_err(de)?;
    let frame = Frame::from_chart(&chart, &xaxis, &yaxis);
    let clip = frame.rect();

    // shaded intervals, under the grid and the curves
    for sh in &plot.shading {
        for &(a, b) in sh.intervals.iter().filter(|(a, b)| a.is_finite() && b.is_finite()) {
            let (pa, pb) = (frame.px_of(a, frame.y.0).0, frame.px_of(b, frame.y.0).0);
            let x0 = pa.min(pb).max(clip.x0).round() as i32;
            let x1 = pa.max(pb).min(clip.x1).round() as i32;
            if x1 >= x0 {
                root.draw(&Rectangle::new(
                    [(x0, clip.y0.round() as i32), (x1.max(x0 + 1), clip.y1.round() as i32)],
                    rgb(sh.colour).filled(),
                ))
                .map_err(de)?;
            }
        }
    }
    chart
        .configure_mesh()
        .disable_x_mesh()
        .axis_style(BLACK.stroke_width(z.thin()))
        .set_all_tick_mark_size(z.px(5.0))
        .bold_line_style(GRID_GREY.stroke_width(z.thin()))
        .light_line_style(MINOR_GREY.stroke_width(z.thin()))
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .label_style(font(z.tick))
        .axis_desc_style(font(z.label))
        .draw()
        .map_err(de)?;

    // series: runs of finite points, split at gaps
    for s in &plot.series {
        let c = rgb(s.colour);
        let mut run: Vec<Pt> = Vec::new();
        let flush = |run: &mut Vec<Pt>| -> Result<(), String> {
            if s.style == OverlayStyle::Dots {
                stroke(root, run, &clip, c, 1, s.style, false, &z)?;
            } else if run.len() == 1 {
                let p = run[0];
                if clip.contains(p) {
                    root.draw(&Circle::new(ipt(p), z.px(2.5).max(2), c.filled()))
                        .map_err(de)?;
                }
            } else if run.len() >= 2 {
                stroke(root, run, &clip, c, z.line(), s.style, false, &z)?;
            }
            run.clear();
            Ok(())
        };
        for (&x, &y) in s.xs.iter().zip(&s.ys) {
            if x.is_finite() && ok_y(y) {
                run.push(frame.px_of(x, ty(y)));
            } else {
                flush(&mut run)?;
            }
        }
        flush(&mut run)?;
    }
    // vertical lines over the curves
    for m in plot.x_marks.iter().filter(|m| m.x.is_finite()) {
        let px = frame.px_of(m.x, frame.y.0).0;
        let pts = [(px, clip.y0), (px, clip.y1)];
        stroke(root, &pts, &clip, rgb(m.colour), z.line(), m.style, false, &z)?;
    }
    root.draw(&Rectangle::new(
        [ipt((clip.x0, clip.y0)), ipt((clip.x1, clip.y1))],
        BLACK.stroke_width(z.thin()),
    ))
    .map_err(de)?;

    draw_markers(
        root,
        &plot.markers,
        |x, y| (x.is_finite() && ok_y(y)).then(|| frame.px_of(x, ty(y))),
        &clip,
        &z,
    )?;
    if no_data {
        draw_centred_note(root, "no finite values", &clip, &z)?;
    }
    let legend_area = IRect {
        x: area.x + pad,
        y: gy + ph + xl + z.px(2.0),
        w: area.w - 2 * pad as u32,
        h: legend_h as u32,
    };
    draw_legend(root, &entries, legend_area, &z)?;
    let cx = area.x + area.w as i32 / 2;
    draw_title(root, &plot.title, cx, area.y + z.px(8.0), z.title)?;
    let style = font(z.tick).color(&DARK_GREY).pos(Pos::new(HPos::Center, VPos::Top));
    for (i, note) in notes.iter().enumerate() {
        let y = area.y + z.px(8.0) + (z.title * 1.35) as i32 + i as i32 * (z.tick * 1.5) as i32;
        root.draw_text(note.as_str(), &style, (cx, y)).map_err(de)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::{keep, linspace};
    use crate::plot::{line_svg, line_svgs_stacked, OverlayStyle, Series, Shading, XMark};

    fn fig3_like() -> Vec<LinePlot> {
        let s = linspace(0.0, 1.0, 301);
        let near = |c: f64, x: f64| (x - c).abs().max(1e-9);
        let sig_r: Vec<f64> = s
            .iter()
            .map(|&x| {
                if (x - 0.62).abs() < 0.01 {
                    f64::INFINITY
                } else {
                    2e-3 / near(0.62, x) + 1e-3
                }
            })
            .collect();
        let sig_r2: Vec<f64> = s.iter().map(|&x| 4e-3 * (1.0 + 3.0 * (x - 0.3).powi(2))).collect();
        let sig_p: Vec<f64> = s
            .iter()
            .map(|&x| {
                if (0.40..0.45).contains(&x) {
                    f64::NAN
                } else {
                    1.5 + (6.0 * x).sin() + 0.05 / near(0.62, x)
                }
            })
            .collect();
        // the located minimum of the lower curve, right of the singularity
        let (imin, _) = sig_p
            .iter()
            .enumerate()
            .filter(|(i, v)| s[*i] > 0.7 && v.is_finite())
            .fold((0, f64::INFINITY), |m, (i, &v)| if v < m.1 { (i, v) } else { m });
        let min_p = (s[imin], sig_p[imin]);
        vec![
            LinePlot {
                title: "Rotational sensitivity along the path".into(),
                x_label: "path parameter s [-]".into(),
                y_label: "sigma_r [rad/mm]".into(),
                series: vec![
                    Series {
                        label: "design A".into(),
                        colour: (31, 119, 180),
                        xs: s.clone(),
                        ys: sig_r,
                        style: OverlayStyle::Solid,
                    },
                    Series {
                        label: "design B".into(),
                        colour: (214, 39, 40),
                        xs: s.clone(),
                        ys: sig_r2,
                        style: OverlayStyle::Dashed,
                    },
                ],
                log_y: true,
                equal_aspect: false,
                full_range: false,
                markers: vec![(0.3, 4e-3, "min design B: 4.0e-3 at s = 0.30".into())],
                shading: Vec::new(),
                x_marks: Vec::new(),
                notes: Vec::new(),
            },
            LinePlot {
                title: "Translational sensitivity along the path".into(),
                x_label: "path parameter s [-]".into(),
                y_label: "sigma_p [mm/mm]".into(),
                series: vec![Series {
                    label: "design A (gap: undefined)".into(),
                    colour: (44, 160, 44),
                    xs: s.clone(),
                    ys: sig_p,
                    style: OverlayStyle::Solid,
                }],
                log_y: false,
                equal_aspect: false,
                full_range: false,
                markers: vec![(min_p.0, min_p.1, format!("min {:.3} at s = {:.2}", min_p.1, min_p.0))],
                shading: Vec::new(),
                x_marks: Vec::new(),
                notes: Vec::new(),
            },
        ]
    }

    #[test]
    fn stacked_line_svg_with_gaps() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fig3.svg");
        std::fs::write(&p, line_svgs_stacked(&p, &fig3_like(), (900, 1000)).unwrap()).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains("<svg"));
        assert!(text.len() > 10_000, "{} bytes", text.len());
        assert!(text.contains("clipped"), "the clipped axis is announced");
        keep(&p);
        // single panel, and an empty one
        let q = dir.path().join("single.svg");
        std::fs::write(&q, line_svg(&q, &fig3_like()[1], (800, 500)).unwrap()).unwrap();
        assert!(std::fs::read_to_string(&q).unwrap().contains("<svg"));
        keep(&q);
        let empty = LinePlot {
            title: "nothing finite".into(),
            x_label: "s [-]".into(),
            y_label: "sigma [-]".into(),
            series: vec![Series {
                label: "all NaN".into(),
                colour: (0, 0, 0),
                xs: vec![0.0, 1.0],
                ys: vec![f64::NAN, f64::INFINITY],
                style: OverlayStyle::Solid,
            }],
            log_y: true,
            equal_aspect: false,
            full_range: false,
            markers: vec![],
            shading: Vec::new(),
            x_marks: Vec::new(),
            notes: Vec::new(),
        };
        let r = dir.path().join("empty.svg");
        std::fs::write(&r, line_svg(&r, &empty, (600, 400)).unwrap()).unwrap();
        assert!(std::fs::read_to_string(&r).unwrap().contains("no finite values"));
        keep(&r);
    }

    #[test]
    fn shading_marks_and_notes() {
        let dir = tempfile::tempdir().unwrap();
        let mut plot = fig3_like().remove(1);
        // an interval beyond the data widens the x range; non-finite ones are skipped
        plot.shading = vec![Shading {
            label: "shaded".into(),
            colour: (210, 210, 210),
            intervals: vec![(0.8, 1.2), (f64::NAN, 0.5)],
        }];
        let mark = |x: f64| XMark {
            x,
            label: "mark".into(),
            colour: (220, 20, 20),
            style: OverlayStyle::Dashed,
        };
        plot.x_marks = vec![mark(0.62), mark(0.7), mark(f64::INFINITY)];
        plot.notes = vec!["first note".into(), "second note".into()];
        let p = dir.path().join("shaded.svg");
        let svg = line_svg(&p, &plot, (800, 500)).unwrap();
        assert_eq!(svg.matches("fill=\"#D2D2D2\"").count(), 2, "one band and its swatch");
        assert_eq!(svg.matches(">\nmark\n<").count(), 1, "one legend entry per label");
        assert!(svg.contains("first note") && svg.contains("second note"));
        std::fs::write(&p, svg).unwrap();
        keep(&p);
    }

    #[test]
    fn line_plot_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.svg");
        let e = line_svgs_stacked(&p, &[], (600, 400)).unwrap_err().to_string();
        assert!(e.contains("bad.svg"), "{e}");
        let mut plot = fig3_like().remove(0);
        plot.series[0].ys.pop();
        let e = line_svg(&p, &plot, (600, 400)).unwrap_err().to_string();
        assert!(e.contains("bad.svg") && e.contains("design A"), "{e}");
        let e = line_svgs_stacked(&p, &fig3_like(), (600, 200)).unwrap_err().to_string();
        assert!(e.contains("panels"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
