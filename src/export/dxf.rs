//! The DXF drawing: a top view (x-y), a side view (x-z) and a 3-D view of
//! the design, side by side on named layers, in the design unit
//! (`$INSUNITS` says which).
//!
//! The side view is the top view's neighbour to the right, the 3-D view the
//! side view's: a point (x, y, z) is drawn at (x, y, 0) in the top view, at
//! (x + dx, z, 0) in the side view and at (x + dx3, y, z) in the 3-D view,
//! dx ([`side_offset`]) stated in the side view's title, dx3 = 2 dx
//! ([`view3d_offset`]) in the 3-D view's. Seen from above (the plan a CAD
//! program opens with) the three views lie apart along x, since dx exceeds
//! the drawing's x extent. Every entity of the two flat views and every TEXT
//! lies in the drawing plane (z = 0); the 3-D view's LINEs have the design's
//! own z. Layers and what each holds:
//!
//! | layer | per flat view (top, side) | 3-D view (x + dx3, y, z) |
//! |---|---|---|
//! | `EXIT_POINTS` | a POINT and a CIRCLE at every exit point A_i | - |
//! | `PAIR_SEGMENTS` | a LINE A_iA_j and a LINE B_iB_j for every pair (1,2), (3,4), (5,6) | the same 6 LINEs |
//! | `PLATFORM` | a POINT and a CIRCLE at every attachment point B_i = P + b_i, the outline (6 LINEs, [`super::scene::outline_order`]), a POINT at P | the outline (6 LINEs) |
//! | `CABLES` | a LINE A_i -> B_i for every cable | the same 6 LINEs, each from A_i to B_i |
//! | `FRAME` | the triangle A*_1 A*_2 A*_3 (3 LINEs; A*_k = a_i - b_i of pair k, as in the layout plot of `cspr optimise`) | the same 3 LINEs |
//! | `TASK_BOX` | the task box's outline (4 LINEs; none without a task box) | the box's 12 edges (none without a task box) |
//! | `TEXT` | labels A1..A6 and B1..B6, the view's title; one note below the views | the view's title (at z = 0) |
//!
//! The platform is drawn at P of the [`Scene`]: the task box centre, or below
//! the exit points when the input has no task box (the note says which).
//! The file's dates are fixed (1970-01-01) and its GUIDs derive from the
//! drawing's content, so one design always gives the same bytes.
//!
//! Every object of the file has a handle, the symbol tables' heads too: the
//! `dxf` crate (0.6.2) writes handles for entities and table records but
//! none for a TABLE head (its generator leaves that as a TODO, and no
//! setting turns it on), so [`dxf_bytes`] adds them to the saved text (see
//! `with_table_handles`); ezdxf's audit then finds nothing to fix.

use dxf::entities::{Circle, Entity, EntityType, Line, ModelPoint, Text};
use dxf::enums::{AcadVersion, DrawingUnits, Units};
use dxf::tables::Layer;
use dxf::{Color, Drawing, Handle, Point};

use super::scene::{Scene, PAIRS};
use crate::design::Vec3;
use crate::spec::{fmt_num, Unit};

/// Layer of the exit points.
pub const EXIT_POINTS: &str = "EXIT_POINTS";
/// Layer of the pair segments (frame and platform sides of each parallelogram).
pub const PAIR_SEGMENTS: &str = "PAIR_SEGMENTS";
/// Layer of the platform's attachment pattern.
pub const PLATFORM: &str = "PLATFORM";
/// Layer of the cables.
pub const CABLES: &str = "CABLES";
/// Layer of the frame triangle.
pub const FRAME: &str = "FRAME";
/// Layer of the task box.
pub const TASK_BOX: &str = "TASK_BOX";
/// Layer of the labels, titles and the note.
pub const TEXT: &str = "TEXT";

/// Every layer with its ACI colour.
pub const LAYERS: [(&str, u8); 7] = [
    (EXIT_POINTS, 1),
    (PAIR_SEGMENTS, 6),
    (PLATFORM, 30),
    (CABLES, 5),
    (FRAME, 8),
    (TASK_BOX, 3),
    (TEXT, 7),
];

/// Circle radius and text height as fractions of the drawing's x extent.
const MARKER: f64 = 0.01;
const TEXT_HEIGHT: f64 = 0.02;

/// `$INSUNITS` of a design unit.
pub fn insunits(unit: Unit) -> Units {
    match unit {
        Unit::Mm => Units::Millimeters,
        Unit::M => Units::Meters,
    }
}

/// One of the two views: the design axes drawn as the drawing's x and y,
/// and the view's shift along the drawing's x.
#[derive(Debug, Clone, Copy)]
struct View {
    axes: (usize, usize),
    shift: f64,
}

impl View {
    fn at(&self, p: &Vec3) -> Point {
        Point::new(p[self.axes.0] + self.shift, p[self.axes.1], 0.0)
    }
}

/// Every design point drawn (exit, attachment, frame and task box corners).
fn drawn_points(s: &Scene) -> Vec<Vec3> {
    let d = s.design;
    let mut pts: Vec<Vec3> = d.a().to_vec();
    pts.extend((0..6).map(|i| s.attachment(i)));
    pts.extend(d.a_star().iter().copied());
    if let Some((lo, hi)) = s.task_box {
        pts.extend([lo, hi]);
    }
    pts
}

/// (min, max) of coordinate `k` over the drawn points.
fn extent(s: &Scene, k: usize) -> (f64, f64) {
    drawn_points(s)
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[k]), hi.max(p[k]))
        })
}

/// The drawing's x extent (the design's scale when everything is at one x).
fn width(s: &Scene) -> f64 {
    let (lo, hi) = extent(s, 0);
    if hi > lo {
        hi - lo
    } else {
        s.design.scale()
    }
}

/// The side view's shift along x: 1.25 times the drawing's x extent,
/// rounded up to two significant digits, so the views never overlap.
pub fn side_offset(s: &Scene) -> f64 {
    let want = 1.25 * width(s);
    let step = 10f64.powf(want.log10().floor() - 1.0);
    let k = (want / step).ceil();
    // k / 10^n, not k * 10^-n: 23 / 10 is 2.3, 23 * 0.1 is 2.3000000000000003
    if step < 1.0 {
        k / (1.0 / step).round()
    } else {
        k * step
    }
}

/// The 3-D view's shift along x: twice [`side_offset`], so it clears the
/// side view as the side view clears the top view.
pub fn view3d_offset(s: &Scene) -> f64 {
    // exact: doubling a binary float only changes its exponent
    2.0 * side_offset(s)
}

fn entity(layer: &str, specific: EntityType) -> Entity {
    let mut e = Entity::new(specific);
    e.common.layer = layer.to_string();
    e
}

fn line(layer: &str, p: Point, q: Point) -> Entity {
    entity(layer, EntityType::Line(Line::new(p, q)))
}

fn marker(layer: &str, p: Point, r: f64) -> [Entity; 2] {
    [
        entity(layer, EntityType::ModelPoint(ModelPoint::new(p.clone()))),
        entity(layer, EntityType::Circle(Circle::new(p, r))),
    ]
}

fn text(at: Point, height: f64, value: String) -> Entity {
    let t = Text {
        location: at,
        text_height: height,
        value,
        ..Default::default()
    };
    entity(TEXT, EntityType::Text(t))
}

/// The entities of one view.
fn view_entities(s: &Scene, v: View, title: String) -> Vec<Entity> {
    let d = s.design;
    let w = width(s);
    let (r, h) = (MARKER * w, TEXT_HEIGHT * w);
    let b: Vec<Vec3> = (0..6).map(|i| s.attachment(i)).collect();
    let mut out = Vec::new();
    for (i, a) in d.a().iter().enumerate() {
        out.extend(marker(EXIT_POINTS, v.at(a), r));
        out.push(text(v.at(&(a + label_shift(v, r))), h, format!("A{}", i + 1)));
    }
    for &(i, j) in &PAIRS {
        out.push(line(PAIR_SEGMENTS, v.at(&d.a()[i]), v.at(&d.a()[j])));
        out.push(line(PAIR_SEGMENTS, v.at(&b[i]), v.at(&b[j])));
    }
    for (i, p) in b.iter().enumerate() {
        out.extend(marker(PLATFORM, v.at(p), r));
        out.push(text(v.at(&(p + label_shift(v, r))), h, format!("B{}", i + 1)));
    }
    let o = s.outline();
    for k in 0..6 {
        out.push(line(PLATFORM, v.at(&b[o[k]]), v.at(&b[o[(k + 1) % 6]])));
    }
    out.push(entity(
        PLATFORM,
        EntityType::ModelPoint(ModelPoint::new(v.at(&s.platform))),
    ));
    for (i, a) in d.a().iter().enumerate() {
        out.push(line(CABLES, v.at(a), v.at(&b[i])));
    }
    let f = d.a_star();
    for k in 0..3 {
        out.push(line(FRAME, v.at(&f[k]), v.at(&f[(k + 1) % 3])));
    }
    if let Some((lo, hi)) = &s.task_box {
        let (i, j) = v.axes;
        let corner = |u: f64, w: f64| {
            let mut p = *lo;
            p[i] = u;
            p[j] = w;
            v.at(&p)
        };
        let c = [
            corner(lo[i], lo[j]),
            corner(hi[i], lo[j]),
            corner(hi[i], hi[j]),
            corner(lo[i], hi[j]),
        ];
        for k in 0..4 {
            out.push(line(TASK_BOX, c[k].clone(), c[(k + 1) % 4].clone()));
        }
    }
    let (x0, _) = extent(s, 0);
    let (_, top) = extent(s, v.axes.1);
    out.push(text(Point::new(x0 + v.shift, top + 2.0 * h, 0.0), h, title));
    out
}

/// The entities of the 3-D view: the design's segments as LINEs at
/// (x + `shift`, y, z), on the layers of the flat views, and its title in
/// the drawing plane above it (as seen from above).
fn view3d_entities(s: &Scene, shift: f64, title: String) -> Vec<Entity> {
    let d = s.design;
    let at = |p: &Vec3| Point::new(p[0] + shift, p[1], p[2]);
    let b: Vec<Vec3> = (0..6).map(|i| s.attachment(i)).collect();
    let mut out = Vec::new();
    for &(i, j) in &PAIRS {
        out.push(line(PAIR_SEGMENTS, at(&d.a()[i]), at(&d.a()[j])));
        out.push(line(PAIR_SEGMENTS, at(&b[i]), at(&b[j])));
    }
    let o = s.outline();
    for k in 0..6 {
        out.push(line(PLATFORM, at(&b[o[k]]), at(&b[o[(k + 1) % 6]])));
    }
    for (i, a) in d.a().iter().enumerate() {
        out.push(line(CABLES, at(a), at(&b[i])));
    }
    let f = d.a_star();
    for k in 0..3 {
        out.push(line(FRAME, at(&f[k]), at(&f[(k + 1) % 3])));
    }
    if let Some((lo, hi)) = &s.task_box {
        // corner m takes hi in the axes whose bit is set; an edge joins two
        // corners that differ in one axis: 12 edges
        let corner = |m: usize| Vec3::from_fn(|k, _| if (m >> k) & 1 == 1 { hi[k] } else { lo[k] });
        for m in 0..8 {
            for k in 0..3 {
                if (m >> k) & 1 == 0 {
                    out.push(line(TASK_BOX, at(&corner(m)), at(&corner(m | (1 << k)))));
                }
            }
        }
    }
    let h = TEXT_HEIGHT * width(s);
    let (x0, _) = extent(s, 0);
    let (_, top) = extent(s, 1);
    out.push(text(Point::new(x0 + shift, top + 2.0 * h, 0.0), h, title));
    out
}

/// Labels sit up and to the right of their point in the view.
fn label_shift(v: View, r: f64) -> Vec3 {
    let mut s = Vec3::zeros();
    s[v.axes.0] = r;
    s[v.axes.1] = r;
    s
}

/// The drawing of a scene: both views, the note, the layers, the header.
pub fn drawing(s: &Scene) -> Drawing {
    let d = s.design;
    let unit = d.unit();
    let dx = side_offset(s);
    let mut dr = Drawing::new();
    dr.header.version = AcadVersion::R2000;
    dr.header.default_drawing_units = insunits(unit);
    dr.header.drawing_units = DrawingUnits::Metric;
    for (name, colour) in LAYERS {
        let l = Layer {
            name: name.to_string(),
            color: Color::from_index(colour),
            ..Default::default()
        };
        dr.add_layer(l);
    }
    let top = View {
        axes: (0, 1),
        shift: 0.0,
    };
    let side = View {
        axes: (0, 2),
        shift: dx,
    };
    let mut entities = view_entities(s, top, format!("TOP VIEW x-y [{unit}]: (x, y) drawn at (x, y)"));
    entities.extend(view_entities(
        s,
        side,
        format!(
            "SIDE VIEW x-z [{unit}]: (x, z) drawn at (x + dx, z), dx = {} {unit}",
            fmt_num(dx)
        ),
    ));
    // no "dx =" in this title: the side view's title and the note are the
    // lines that state dx
    let dx3 = view3d_offset(s);
    entities.extend(view3d_entities(
        s,
        dx3,
        format!(
            "3-D VIEW x-y-z [{unit}]: (x, y, z) drawn at (x + dx3, y, z), dx3 = {} {unit} (twice dx)",
            fmt_num(dx3)
        ),
    ));
    let h = TEXT_HEIGHT * width(s);
    let (x0, _) = extent(s, 0);
    let low = extent(s, 1).0.min(extent(s, 2).0);
    entities.push(text(
        Point::new(x0, low - 3.0 * h, 0.0),
        h,
        format!(
            "cspr export of {} [{unit}]: {}; side view shifted by dx = {} {unit} along x",
            dxf_text(d.name()),
            s.placement_note(),
            fmt_num(dx)
        ),
    ));
    for e in entities {
        dr.add_entity(e);
    }
    let (x1, hi) = (extent(s, 0).1, extent(s, 1).1.max(extent(s, 2).1));
    let (z0, z1) = extent(s, 2);
    dr.header.minimum_drawing_extents = Point::new(x0 - 2.0 * h, low - 4.0 * h, z0.min(0.0));
    dr.header.maximum_drawing_extents = Point::new(x1 + dx3 + 2.0 * h, hi + 4.0 * h, z1.max(0.0));
    fix_identity(&mut dr, &crate::export::csv::cables_csv(d), s);
    dr
}

/// User text for a DXF string: DXF escapes a character as \\U+XXXX, four
/// hex digits, so one above U+FFFF (an emoji) would be read as another
/// character followed by a digit, and a control character (a line break,
/// a tab, an escape) has no glyph in a TEXT entity; such characters are
/// written as the text "[U+XXXX]" instead. A backslash, which starts an escape in DXF text (the
/// `dxf` crate reads the six characters after it as one, and drops them at
/// the end of a string), is written as the escape \\U+005C.
pub fn dxf_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c == '\\' {
            out.push_str("\\U+005C");
        } else if (c as u32) > 0xFFFF || c.is_control() {
            out.push_str(&format!("[U+{:04X}]", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

/// Fixed dates and content-derived GUIDs (the crate's defaults are the
/// clock and random numbers): the same scene gives the same bytes.
fn fix_identity(dr: &mut Drawing, table: &str, s: &Scene) {
    let epoch = "1970-01-01T00:00:00Z";
    if let (Ok(local), Ok(utc)) = (epoch.parse(), epoch.parse()) {
        dr.header.creation_date = local;
        dr.header.update_date = local;
        dr.header.creation_date_universal = utc;
        dr.header.update_date_universal = utc;
    }
    let content = format!("{}\n{table}{}", s.design.name(), s.placement_note());
    if let Ok(g) = guid(&content, "fingerprint").parse() {
        dr.header.fingerprint_guid = g;
    }
    if let Ok(g) = guid(&content, "version").parse() {
        dr.header.version_guid = g;
    }
}

/// A version-4-shaped GUID from the SHA-256 of `salt` and `content`.
fn guid(content: &str, salt: &str) -> String {
    use sha2::{Digest, Sha256};
    let h = Sha256::digest(format!("{salt}\n{content}").as_bytes());
    let mut b: [u8; 16] = [0; 16];
    b.copy_from_slice(&h[..16]);
    b[6] = (b[6] & 0x0f) | 0x40;
    b[8] = (b[8] & 0x3f) | 0x80;
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..]
    )
}

/// The symbol tables a DXF R2000 file can have (APPID, BLOCK_RECORD,
/// DIMSTYLE, LAYER, LTYPE, STYLE, UCS, VIEW, VPORT): the handles reserved
/// for their heads.
const SYMBOL_TABLES: u64 = 9;

/// The drawing as DXF text (ASCII DXF, version R2000), every TABLE head
/// with a handle of its own.
pub fn dxf_bytes(s: &Scene) -> Result<Vec<u8>, dxf::DxfError> {
    let mut dr = drawing(s);
    // handles for the table heads, taken before the save writes $HANDSEED
    // (the next free handle), so that the seed stays above every handle
    let first = dr.header.next_available_handle;
    dr.header.next_available_handle = Handle(first.0 + SYMBOL_TABLES);
    let mut out = Vec::new();
    dr.save(&mut out)?;
    Ok(with_table_handles(&out, first))
}

/// The saved ASCII DXF with a handle (group code 5) after the name of every
/// TABLE head, the k-th head getting `first` + k. Why by hand: the `dxf`
/// crate (0.6.2) writes `0 TABLE / 2 NAME / 100 AcDbSymbolTable / 70 0`
/// with no handle (its table writer generator has the handle as a TODO, and
/// neither a header setting nor `normalize()` adds one), and ezdxf repairs
/// each such head on loading ("Fixed invalid table head handle", 7 fixes
/// per file; a reader that checks handles may refuse the file). The text is walked as (code, value) line pairs, so a
/// value that reads "TABLE" is never taken for a head; only the pair
/// `2 NAME` right after `0 TABLE` gains a `5 HANDLE` behind it, the place
/// the DXF reference gives it.
fn with_table_handles(dxf: &[u8], first: Handle) -> Vec<u8> {
    let lines: Vec<&[u8]> = dxf.split_inclusive(|&c| c == b'\n').collect();
    let trim = |l: &[u8]| -> Vec<u8> { l.iter().copied().filter(|c| !c.is_ascii_whitespace()).collect() };
    let mut out = Vec::with_capacity(dxf.len() + 64);
    let mut next = first;
    let mut head = false;
    for pair in lines.chunks(2) {
        out.extend(pair.iter().flat_map(|l| l.iter()));
        let (code, value) = (trim(pair[0]), pair.get(1).map(|v| trim(v)));
        if head && code == b"2" {
            out.extend(format!("  5\r\n{}\r\n", next.as_string()).bytes());
            next = next.next_handle_value();
        }
        head = code == b"0" && value.as_deref() == Some(b"TABLE");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(dr: &Drawing, layer: &str) -> usize {
        dr.entities().filter(|e| e.common.layer == layer).count()
    }

    #[test]
    fn layers_hold_what_the_table_says() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let lo = Vec3::new(-0.5, -0.5, -2.0);
        let hi = Vec3::new(0.5, 0.5, -1.0);
        let with_box = drawing(&Scene::new(&d, Some((lo, hi))));
        // (layer, per flat view, in the 3-D view)
        let expected = [
            (EXIT_POINTS, 12, 0),
            (PAIR_SEGMENTS, 6, 6),
            (PLATFORM, 19, 6),
            (CABLES, 6, 6),
            (FRAME, 3, 3),
            (TASK_BOX, 4, 12),
            (TEXT, 13, 1),
        ];
        for (layer, n, n3) in expected {
            let note = usize::from(layer == TEXT);
            assert_eq!(count(&with_box, layer), 2 * n + n3 + note, "{layer}");
        }
        assert_eq!(count(&drawing(&Scene::new(&d, None)), TASK_BOX), 0);
    }

    #[test]
    fn same_scene_same_bytes_and_the_unit_in_the_header() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let s = Scene::new(&d, None);
        let first = dxf_bytes(&s).unwrap();
        assert_eq!(first, dxf_bytes(&s).unwrap());
        let back = Drawing::load(&mut first.as_slice()).unwrap();
        assert_eq!(back.header.default_drawing_units, insunits(d.unit()));
    }

    #[test]
    fn every_table_head_gets_a_handle_below_the_seed() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let bytes = dxf_bytes(&Scene::new(&d, None)).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        let pairs: Vec<(&str, &str)> = text
            .split("\r\n")
            .collect::<Vec<_>>()
            .chunks(2)
            .filter(|p| p.len() == 2)
            .map(|p| (p[0].trim(), p[1]))
            .collect();
        let heads: Vec<usize> = (0..pairs.len()).filter(|&k| pairs[k] == ("0", "TABLE")).collect();
        assert!(heads.len() >= 7 && heads.len() as u64 <= SYMBOL_TABLES, "{heads:?}");
        let hex = |v: &str| u64::from_str_radix(v, 16).unwrap();
        let seed = (0..pairs.len())
            .find(|&k| pairs[k] == ("9", "$HANDSEED"))
            .map(|k| hex(pairs[k + 1].1))
            .unwrap();
        // the handles of the objects: code 5 after the HEADER section (whose
        // $HANDSEED is a code 5 too)
        let header_end = pairs.iter().position(|&p| p == ("0", "ENDSEC")).unwrap();
        let mut handles: Vec<u64> = pairs[header_end..]
            .iter()
            .filter(|p| p.0 == "5")
            .map(|p| hex(p.1))
            .collect();
        for &k in &heads {
            assert_eq!(pairs[k + 1].0, "2", "a table name after 0 TABLE");
            assert_eq!(pairs[k + 2].0, "5", "a handle after the name of {}", pairs[k + 1].1);
        }
        assert!(handles.iter().all(|&h| h > 0 && h < seed), "seed {seed:X}");
        let n = handles.len();
        handles.sort_unstable();
        handles.dedup();
        assert_eq!(handles.len(), n, "every handle once");
        // the crate still reads it, and finds the same drawing
        let back = Drawing::load(&mut bytes.as_slice()).unwrap();
        assert_eq!(
            back.entities().count(),
            drawing(&Scene::new(&d, None)).entities().count()
        );
    }

    #[test]
    fn side_offset_clears_the_top_view() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let s = Scene::new(&d, None);
        let dx = side_offset(&s);
        assert!(dx > width(&s) && dx <= 1.4 * width(&s), "dx {dx}, width {}", width(&s));
        // two significant digits, printed without rounding noise
        assert!(crate::spec::fmt_num(dx).len() <= 4, "{dx}");
    }
}
