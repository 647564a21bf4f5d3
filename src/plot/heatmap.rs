//! Heatmaps: the colour map of the cells, the mask's hatching, zero-contour
//! overlays, axes, markers, the colour bar and the legend.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use super::annotations::{draw_centred_note, draw_markers, draw_title, marker_entries};
use super::axes::{fmt_sig, linear_axis, log_axis, robust_range, DataRange};
use super::colour::{lighten, rgb, viridis, CLASS_COLOURS, HATCH_GREY, UNDEFINED_GREY};
use super::contour::zero_contour;
use super::draw::{de, stroke, Sizes};
use super::geometry::{Frame, IRect, Pt};
use super::legend::{draw_legend, legend_height, Hatch, LegendEntry, Swatch, HATCH_PATTERNS};
use super::text::{font, max_text_w};
use super::{ColourScale, Heatmap, Outside};

pub(super) fn draw_heatmap<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, map: &Heatmap) -> Result<(), String> {
    let (w, h) = root.dim_in_pixel();
    let z = Sizes::for_panel(w, h, true);
    root.fill(&WHITE).map_err(de)?;
    let (nx, ny) = (map.nx, map.ny);
    let n = nx * ny;
    let inside = |i: usize| map.mask.is_none_or(|m| m[i]);

    // plotted coordinate of each cell: NaN = undefined, -inf = below a log scale
    let t: Vec<f64> = map
        .values
        .iter()
        .map(|&v| match map.scale {
            _ if !v.is_finite() => f64::NAN,
            ColourScale::Linear => v,
            ColourScale::Log if v > 0.0 => v.log10(),
            ColourScale::Log => f64::NEG_INFINITY,
        })
        .collect();
    let any_undefined = t.iter().any(|v| v.is_nan());
    let any_outside = map.mask.is_some_and(|m| m.iter().any(|&b| !b));
    // the colour range comes from the region of interest when it has finite values
    let use_inside = (0..n).any(|i| inside(i) && t[i].is_finite());
    let counted = |i: usize| !use_inside || inside(i);
    let mut pool: Vec<f64> = (0..n)
        .filter(|&i| counted(i) && t[i].is_finite())
        .map(|i| t[i])
        .collect();
    let (raw_min, raw_max) = (0..n)
        .filter(|&i| counted(i) && map.values[i].is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| {
            (lo.min(map.values[i]), hi.max(map.values[i]))
        });
    let any_below = (0..n).any(|i| counted(i) && t[i] == f64::NEG_INFINITY);
    let range = robust_range(&mut pool, 0.01, 1.0, 0.0);
    let no_data = range.is_none();
    let mut cr = range.unwrap_or(DataRange {
        lo: 0.0,
        hi: 1.0,
        clipped_lo: false,
        clipped_hi: false,
        min: 0.0,
        max: 1.0,
    });
    if any_below {
        cr.clipped_lo = true;
    }

    // cell colours (before masking)
    let colour_of = |tv: f64| -> RGBColor {
        if tv.is_nan() {
            UNDEFINED_GREY
        } else {
            viridis((tv - cr.lo) / (cr.hi - cr.lo))
        }
    };
    let cell_colour: Vec<RGBColor> = t.iter().map(|&tv| colour_of(tv)).collect();

    // legend
    let mut entries: Vec<LegendEntry> = Vec::new();
    let contours: Vec<Vec<Vec<Pt>>> = map
        .overlays
        .iter()
        .map(|o| zero_contour(&o.field, nx, ny, map.x, map.y))
        .collect();
    for (o, c) in map.overlays.iter().zip(&contours) {
        entries.push(LegendEntry {
            swatch: Swatch::Line(rgb(o.colour), o.style),
            text: if c.is_empty() {
                format!("{} (not in view)", o.label)
            } else {
                o.label.clone()
            },
        });
    }
    if any_undefined {
        entries.push(LegendEntry {
            swatch: Swatch::Patch(UNDEFINED_GREY, None),
            text: "singular / undefined".into(),
        });
    }
    // the hatch of each cell outside the mask, and one legend entry per hatch in use
    let one = Hatch {
        pattern: 0,
        colour: HATCH_GREY,
    };
    let class_hatch = |k: usize| Hatch {
        pattern: k % HATCH_PATTERNS,
        colour: CLASS_COLOURS[k % CLASS_COLOURS.len()],
    };
    let hatch_of = |i: usize| match &map.outside {
        Outside::One(_) => one,
        Outside::Classes { class, .. } => class_hatch(class[i]),
    };
    let patch = lighten(viridis(0.5), 0.6);
    match &map.outside {
        Outside::One(label) if any_outside => entries.push(LegendEntry {
            swatch: Swatch::Patch(patch, Some(one)),
            text: label.clone(),
        }),
        Outside::One(_) => {}
        Outside::Classes { class, labels } => {
            for (k, label) in labels.iter().enumerate() {
                if (0..n).any(|i| !inside(i) && class[i] == k) {
                    entries.push(LegendEntry {
                        swatch: Swatch::Patch(patch, Some(class_hatch(k))),
                        text: label.clone(),
                    });
                }
            }
        }
    }
    let dxc = (map.x.1 - map.x.0) / (nx - 1) as f64;
    let dyc = (map.y.1 - map.y.0) / (ny - 1) as f64;
    let (xlo, xhi) = (map.x.0 - dxc / 2.0, map.x.1 + dxc / 2.0);
    let (ylo, yhi) = (map.y.0 - dyc / 2.0, map.y.1 + dyc / 2.0);
    let shown: Vec<bool> = map
        .markers
        .iter()
        .map(|&(mx, my, _)| (xlo..=xhi).contains(&mx) && (ylo..=yhi).contains(&my))
        .collect();
    entries.extend(marker_entries(&map.markers, &shown));

    // layout
    let pad = z.px(12.0);
    let title_h = (z.title * 1.9).ceil() as i32;
    let legend_h = legend_height(root, &entries, w - 2 * pad as u32, &z) as i32;
    let xl = (z.tick * 1.3 + z.label * 1.6 + 10.0 * z.s).ceil() as i32; // x label area
    let top_note = (z.tick * 1.6).ceil() as i32; // room above the plot for the colour-bar note
    let avail_h = h as i32 - title_h - legend_h - xl - top_note - pad;

    // colour bar column: bar, ticks, labels, rotated label
    let cb_target = ((avail_h as f64 / (45.0 * z.s)) as usize).clamp(2, 10);
    let caxis = match map.scale {
        ColourScale::Linear => linear_axis(cr.lo, cr.hi, cb_target),
        ColourScale::Log => log_axis(cr.lo, cr.hi, cb_target),
    };
    let ctick_labels: Vec<String> = caxis.ticks.iter().map(|&v| caxis.label(v)).collect();
    let bar_w = z.px(22.0);
    let low_note = if any_below && map.scale == ColourScale::Log {
        format!("min {} (≤ 0 at bottom)", fmt_sig(raw_min, 3))
    } else {
        format!("min {}", fmt_sig(raw_min, 3))
    };
    let note_texts: Vec<String> = [
        cr.clipped_hi.then(|| format!("max {}", fmt_sig(raw_max, 3))),
        cr.clipped_lo.then(|| low_note.clone()),
    ]
    .into_iter()
    .flatten()
    .collect();
    let cb_w = bar_w
        + z.px(8.0)
        + (max_text_w(root, &ctick_labels, z.tick) as i32).max(max_text_w(root, &note_texts, z.tick) as i32 - bar_w)
        + z.px(10.0)
        + (z.label * 1.3).ceil() as i32;

    // y axis ticks and label area (first guess of the height)
    let y_target = |ph: i32| ((ph as f64 / (55.0 * z.s)) as usize).clamp(2, 10);
    let mut yaxis = linear_axis(ylo, yhi, y_target(avail_h));
    let ylabels: Vec<String> = yaxis.ticks.iter().map(|&v| yaxis.label(v)).collect();
    let yl = max_text_w(root, &ylabels, z.tick) as i32 + (z.label * 1.3 + 14.0 * z.s).ceil() as i32;
    let x_probe = linear_axis(xlo, xhi, 8);
    let x_end_w = max_text_w(root, &[x_probe.label(xlo), x_probe.label(xhi), "-0000".into()], z.tick) as i32;
    let right_margin = x_end_w / 2 + z.px(4.0);
    let cb_gap = z.px(18.0);
    let avail_w = w as i32 - 2 * pad - yl - right_margin - cb_gap - cb_w;
    if avail_w < 50 || avail_h < 50 {
        return Err(format!(
            "image {w} x {h} px is too small for the plot, its labels and legend"
        ));
    }
    // equal aspect (same unit on both axes) when it costs at most a factor 3
    let (mut pw, mut ph) = (avail_w, avail_h);
    let data_ratio = (xhi - xlo) / (yhi - ylo);
    let pix_ratio = pw as f64 / ph as f64;
    if (data_ratio / pix_ratio).max(pix_ratio / data_ratio) <= 3.0 {
        if pix_ratio > data_ratio {
            pw = (ph as f64 * data_ratio).round() as i32;
        } else {
            ph = (pw as f64 / data_ratio).round() as i32;
        }
    }
    if ph != avail_h {
        yaxis = linear_axis(ylo, yhi, y_target(ph));
    }
    let xaxis = linear_axis(xlo, xhi, ((pw as f64 / (85.0 * z.s)) as usize).clamp(2, 10));
    let group_w = yl + pw + right_margin + cb_gap + cb_w;
    let gx = (w as i32 - group_w) / 2;
    let gy = title_h + top_note + (avail_h - ph) / 2;

    // chart (axes by plotters)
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

    // cells, pixel by pixel (works for any grid density), then the mask hatching
    let (cx0, cx1) = (clip.x0.round() as i32, clip.x1.round() as i32);
    let (cy0, cy1) = (clip.y0.round() as i32, clip.y1.round() as i32);
    let cols: Vec<usize> = (cx0..=cx1)
        .map(|px| {
            let (x, _) = frame.data_at(px as f64, frame.py.0);
            (((x - map.x.0) / dxc).round().max(0.0) as usize).min(nx - 1)
        })
        .collect();
    for py in cy0..=cy1 {
        let (_, y) = frame.data_at(frame.px.0, py as f64);
        let iy = (((y - map.y.0) / dyc).round().max(0.0) as usize).min(ny - 1);
        for (k, px) in (cx0..=cx1).enumerate() {
            let i = iy * nx + cols[k];
            let c = if inside(i) {
                cell_colour[i]
            } else {
                let h = hatch_of(i);
                if h.at(px, py) {
                    h.colour
                } else {
                    lighten(cell_colour[i], 0.6)
                }
            };
            root.draw_pixel((px, py), &c).map_err(de)?;
        }
    }

    // overlays: zero contours
    for (o, lines) in map.overlays.iter().zip(&contours) {
        for line in lines {
            let pts: Vec<Pt> = line.iter().map(|&(x, y)| frame.px_of(x, y)).collect();
            stroke(root, &pts, &clip, rgb(o.colour), z.line() + 1, o.style, true, &z)?;
        }
    }

    // axes, ticks, labels
    chart
        .configure_mesh()
        .disable_mesh()
        .axis_style(BLACK.stroke_width(z.thin()))
        .set_all_tick_mark_size(z.px(5.0))
        .x_desc(map.x_label.as_str())
        .y_desc(map.y_label.as_str())
        .label_style(font(z.tick))
        .axis_desc_style(font(z.label))
        .draw()
        .map_err(de)?;
    root.draw(&Rectangle::new([(cx0, cy0), (cx1, cy1)], BLACK.stroke_width(z.thin())))
        .map_err(de)?;

    // markers
    draw_markers(
        root,
        &map.markers,
        |x, y| (x.is_finite() && y.is_finite()).then(|| frame.px_of(x, y)),
        &clip,
        &z,
    )?;

    if no_data {
        draw_centred_note(root, "no finite values", &clip, &z)?;
    }

    // colour bar, aligned with the plot
    let bx0 = gx + yl + pw + right_margin + cb_gap;
    let tri = z.px(12.0);
    let bar_top = cy0 + if cr.clipped_hi { tri } else { 0 };
    let bar_bot = cy1 - if cr.clipped_lo { tri } else { 0 };
    let bar_y = |tv: f64| bar_bot as f64 - (tv - cr.lo) / (cr.hi - cr.lo) * (bar_bot - bar_top) as f64;
    for py in bar_top..=bar_bot {
        let u = (bar_bot - py) as f64 / (bar_bot - bar_top).max(1) as f64;
        let c = if no_data { UNDEFINED_GREY } else { viridis(u) };
        root.draw(&Rectangle::new([(bx0, py), (bx0 + bar_w, py + 1)], c.filled()))
            .map_err(de)?;
    }
    root.draw(&Rectangle::new(
        [(bx0, bar_top), (bx0 + bar_w, bar_bot)],
        BLACK.stroke_width(z.thin()),
    ))
    .map_err(de)?;
    let tick_style = font(z.tick).pos(Pos::new(HPos::Left, VPos::Center));
    if !no_data {
        for (tv, label) in caxis.ticks.iter().zip(&ctick_labels) {
            let y = bar_y(*tv).round() as i32;
            root.draw(&PathElement::new(
                vec![(bx0 + bar_w - z.px(5.0), y), (bx0 + bar_w + z.px(4.0), y)],
                BLACK.stroke_width(z.thin()),
            ))
            .map_err(de)?;
            root.draw_text(label, &tick_style, (bx0 + bar_w + z.px(7.0), y))
                .map_err(de)?;
        }
        for &m in &caxis.minor {
            let y = bar_y(m).round() as i32;
            root.draw(&PathElement::new(
                vec![(bx0 + bar_w - z.px(3.0), y), (bx0 + bar_w, y)],
                BLACK.stroke_width(z.thin()),
            ))
            .map_err(de)?;
        }
    }
    // out-of-range triangles with the extreme value
    let note_style = font(z.tick * 0.9).pos(Pos::new(HPos::Left, VPos::Bottom));
    // a filled, outlined triangle from the bar's end `base_y` to its tip
    let triangle = |tip_y: i32, base_y: i32, fill: f64| -> Result<(), String> {
        let tip = (bx0 + bar_w / 2, tip_y);
        let poly = vec![tip, (bx0, base_y), (bx0 + bar_w, base_y)];
        root.draw(&Polygon::new(poly.clone(), viridis(fill).filled()))
            .map_err(de)?;
        root.draw(&PathElement::new(
            [poly, vec![tip]].concat(),
            BLACK.stroke_width(z.thin()),
        ))
        .map_err(de)
    };
    if cr.clipped_hi {
        triangle(cy0, bar_top, 1.0)?;
        root.draw_text(
            &format!("max {}", fmt_sig(raw_max, 3)),
            &note_style,
            (bx0, cy0 - z.px(3.0)),
        )
        .map_err(de)?;
    }
    if cr.clipped_lo {
        triangle(cy1, bar_bot, 0.0)?;
        let style = font(z.tick * 0.9).pos(Pos::new(HPos::Left, VPos::Top));
        root.draw_text(&low_note, &style, (bx0, cy1 + z.px(3.0))).map_err(de)?;
    }
    let label_x = bx0 + bar_w + z.px(8.0) + max_text_w(root, &ctick_labels, z.tick) as i32 + z.px(10.0);
    let label_style = font(z.label)
        .pos(Pos::new(HPos::Center, VPos::Top))
        .transform(FontTransform::Rotate270);
    root.draw_text(&map.colour_label, &label_style, (label_x, (cy0 + cy1) / 2))
        .map_err(de)?;

    // legend below the x label area, title on top
    let legend_area = IRect {
        x: pad,
        y: gy + ph + xl + z.px(4.0),
        w: w - 2 * pad as u32,
        h: legend_h as u32,
    };
    draw_legend(root, &entries, legend_area, &z)?;
    draw_title(root, &map.title, w as i32 / 2, z.px(10.0), z.title)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::{keep, linspace, PNG_SIGNATURE};
    use crate::plot::{heatmap_png, Overlay, OverlayStyle};

    /// 120 x 80 cells over x in [-60, 60] mm, y in [-40, 40] mm: an index that
    /// blows up near the line y = 0.4 x + 5 (non-finite on a stripe), a mask
    /// (ellipse), a circle overlay (r = 25) and a line overlay (x = 30).
    fn synthetic(nx: usize, ny: usize) -> (Vec<f64>, Vec<bool>, Vec<f64>, Vec<f64>) {
        let (xs, ys) = (linspace(-60.0, 60.0, nx), linspace(-40.0, 40.0, ny));
        let (mut v, mut m, mut circle, mut line) = (vec![], vec![], vec![], vec![]);
        for &y in &ys {
            for &x in &xs {
                let d = (y - 0.4 * x - 5.0).abs() / (1.0f64 + 0.16).sqrt();
                v.push(if d < 1.2 {
                    f64::NAN
                } else {
                    0.02 * (1.0 + 0.01 * x) / d.powi(2)
                });
                m.push((x / 56.0).powi(2) + (y / 37.0).powi(2) < 1.0);
                circle.push(25.0 * 25.0 - x * x - y * y);
                line.push(x - 30.0);
            }
        }
        (v, m, circle, line)
    }

    fn heatmap_of<'a>(
        v: &'a [f64],
        m: &'a [bool],
        circle: Vec<f64>,
        line: Vec<f64>,
        nx: usize,
        ny: usize,
    ) -> Heatmap<'a> {
        Heatmap {
            title: "sigma_r over the plane z = 300 mm".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            colour_label: "sigma_r [rad/mm]".into(),
            x: (-60.0, 60.0),
            y: (-40.0, 40.0),
            nx,
            ny,
            values: v,
            mask: Some(m),
            outside: Default::default(),
            scale: ColourScale::Log,
            overlays: vec![
                Overlay {
                    label: "SEW boundary (tension margin = 0)".into(),
                    colour: (255, 255, 255),
                    field: circle,
                    style: OverlayStyle::Solid,
                },
                Overlay {
                    label: "plane Pi (det M_sup = 0)".into(),
                    colour: (220, 30, 30),
                    field: line,
                    style: OverlayStyle::Dashed,
                },
            ],
            markers: vec![
                (10.0, 20.0, "exit point A".into()),
                (-35.0, -12.0, "exit point B".into()),
            ],
        }
    }

    #[test]
    fn heatmap_png_with_singular_stripe_mask_overlays_log_scale() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("heatmap.png");
        let (v, m, c, l) = synthetic(120, 80);
        assert!(v.iter().any(|x| x.is_nan()));
        let map = heatmap_of(&v, &m, c, l, 120, 80);
        std::fs::write(&p, heatmap_png(&p, &map, (1000, 700)).unwrap()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.starts_with(PNG_SIGNATURE));
        assert!(bytes.len() > 20_000, "{} bytes", bytes.len());
        // nothing but the image is left in the folder
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        keep(&p);
    }

    #[test]
    fn heatmap_linear_scale_small_image_and_dense_grid() {
        let dir = tempfile::tempdir().unwrap();
        let (nx, ny) = (400, 300);
        let (v, m, c, l) = synthetic(nx, ny);
        let mut map = heatmap_of(&v, &m, c, l, nx, ny);
        map.scale = ColourScale::Linear;
        map.mask = None;
        let p = dir.path().join("heatmap-linear.png");
        std::fs::write(&p, heatmap_png(&p, &map, (640, 420)).unwrap()).unwrap();
        assert!(std::fs::read(&p).unwrap().starts_with(PNG_SIGNATURE));
        keep(&p);
    }

    #[test]
    fn heatmap_all_nan_says_no_finite_values() {
        let dir = tempfile::tempdir().unwrap();
        let v = vec![f64::NAN; 30 * 20];
        let map = Heatmap {
            title: "all singular".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            colour_label: "sigma_p [-]".into(),
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            nx: 30,
            ny: 20,
            values: &v,
            mask: None,
            outside: Default::default(),
            scale: ColourScale::Log,
            overlays: vec![Overlay {
                label: "nothing".into(),
                colour: (0, 0, 0),
                field: vec![f64::NAN; 600],
                style: OverlayStyle::Solid,
            }],
            markers: vec![(f64::NAN, 0.5, "nowhere".into())],
        };
        let p = dir.path().join("empty.png");
        std::fs::write(&p, heatmap_png(&p, &map, (500, 400)).unwrap()).unwrap();
        assert!(std::fs::read(&p).unwrap().starts_with(PNG_SIGNATURE));
        keep(&p);
    }

    #[test]
    fn heatmap_errors_name_the_file_and_leave_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.png");
        let v = vec![1.0; 10];
        let mut map = Heatmap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colour_label: String::new(),
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            nx: 4,
            ny: 4,
            values: &v,
            mask: None,
            outside: Default::default(),
            scale: ColourScale::Linear,
            overlays: vec![],
            markers: vec![],
        };
        let e = heatmap_png(&p, &map, (600, 400)).unwrap_err().to_string();
        assert!(e.contains("bad.png") && e.contains("values has 10"), "{e}");
        map.nx = 5;
        map.ny = 2;
        map.x = (1.0, f64::NAN);
        let e = heatmap_png(&p, &map, (600, 400)).unwrap_err().to_string();
        assert!(e.contains("x range"), "{e}");
        map.x = (0.0, 1.0);
        let e = heatmap_png(&p, &map, (10, 10)).unwrap_err().to_string();
        assert!(e.contains("image size"), "{e}");
        // a legend too tall for the image: a drawing error, and no partial file
        map.markers = (0..80).map(|i| (0.5, 0.5, format!("marker number {i}"))).collect();
        let e = heatmap_png(&p, &map, (300, 200)).unwrap_err().to_string();
        assert!(e.contains("bad.png") && e.contains("too small"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
