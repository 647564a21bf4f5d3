//! What a plot is made of: the descriptions callers fill in (heatmaps, line
//! plots and their series, overlays, shading, vertical marks).

/// How heatmap values are mapped to colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColourScale {
    /// The value itself.
    #[default]
    Linear,
    /// log10 of the value, for indices that blow up near singularities.
    /// Values <= 0 get the lowest colour (and the colour bar shows a
    /// "below range" triangle).
    Log,
}

/// Line style of an overlay contour or a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OverlayStyle {
    /// A continuous line.
    #[default]
    Solid,
    /// A dashed line (dashes measured in pixels along the curve).
    Dashed,
    /// No line: a small filled dot at every point (a scatter plot, e.g. a
    /// cloud of samples); NaN points are skipped.
    Dots,
}

/// A curve drawn over a heatmap: the zero-level contour of `field`.
#[derive(Debug, Clone)]
pub struct Overlay {
    /// Legend text.
    pub label: String,
    /// Line colour (RGB).
    pub colour: (u8, u8, u8),
    /// Same nx*ny grid as the heatmap, row-major: index = iy*nx + ix.
    /// Non-finite samples give no crossing.
    pub field: Vec<f64>,
    /// Solid or dashed.
    pub style: OverlayStyle,
}

/// A colour map of a scalar on a regular grid, with overlays and markers.
#[derive(Debug, Clone)]
pub struct Heatmap<'a> {
    /// Title, drawn on top.
    pub title: String,
    /// Horizontal axis label, with unit, e.g. `"x [mm]"`.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// Colour-bar label, with unit, e.g. "sigma_r [rad/mm]".
    pub colour_label: String,
    /// First and last cell centre along x (inclusive).
    pub x: (f64, f64),
    /// First and last cell centre along y (inclusive).
    pub y: (f64, f64),
    /// Number of cells along x (at least 2).
    pub nx: usize,
    /// Number of cells along y (at least 2).
    pub ny: usize,
    /// nx*ny values, row-major (iy*nx + ix), cell centres at
    /// linspace(x.0, x.1, nx) and linspace(y.0, y.1, ny). Non-finite values
    /// (singular, undefined) are drawn in a neutral grey and listed in the
    /// legend as "singular / undefined".
    pub values: &'a [f64],
    /// false = outside (e.g. outside the static equilibrium workspace, or
    /// an infeasible design): drawn lighter and hatched as `outside` says.
    /// The colour range is taken from the cells inside when there are any.
    pub mask: Option<&'a [bool]>,
    /// How the cells outside `mask` are hatched and named in the legend.
    pub outside: Outside,
    /// Linear or log10 colour scale.
    pub scale: ColourScale,
    /// Zero-level contours drawn over the map.
    pub overlays: Vec<Overlay>,
    /// Labelled points (x, y, label). Short labels (at most 8 characters
    /// each) are written next to the points; otherwise the points are
    /// numbered and the labels listed in the legend. Points off the map are
    /// listed as "(off the plot)".
    pub markers: Vec<(f64, f64, String)>,
}

/// How a heatmap hatches the cells outside its mask, and the legend
/// entries it gives them.
#[derive(Debug, Clone, PartialEq)]
pub enum Outside {
    /// One grey hatch, with this legend text.
    One(String),
    /// One hatch pattern and colour per class, each class with its legend
    /// text (listed when some cell of the class is outside the mask).
    Classes {
        /// per cell (as the values), its class: an index of `labels`
        /// (ignored for the cells inside the mask)
        class: Vec<usize>,
        /// the legend text of each class
        labels: Vec<String>,
    },
}

impl Default for Outside {
    fn default() -> Self {
        Outside::One("outside".into())
    }
}

/// One curve of a line plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text (empty: no legend entry, e.g. the dots of a line already
    /// in the legend).
    pub label: String,
    /// Line colour (RGB).
    pub colour: (u8, u8, u8),
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates, same length as `xs`; non-finite values (and values <= 0 on
    /// a log axis) leave a gap in the line.
    pub ys: Vec<f64>,
    /// Solid or dashed.
    pub style: OverlayStyle,
}

/// Shaded intervals of the x axis of a line plot, across the whole height
/// and under the curves (e.g. the samples outside the static equilibrium
/// workspace), with one legend entry.
#[derive(Debug, Clone, Default)]
pub struct Shading {
    /// Legend text.
    pub label: String,
    /// Fill colour (RGB).
    pub colour: (u8, u8, u8),
    /// (from, to) intervals of x; non-finite ones are skipped. The x range
    /// of the plot covers them.
    pub intervals: Vec<(f64, f64)>,
}

/// A vertical line across a line plot at `x` (e.g. a singularity).
#[derive(Debug, Clone)]
pub struct XMark {
    /// Abscissa (skipped when non-finite; the x range covers it).
    pub x: f64,
    /// Legend text; marks with the same label share one entry.
    pub label: String,
    /// Line colour (RGB).
    pub colour: (u8, u8, u8),
    /// Solid or dashed.
    pub style: OverlayStyle,
}

/// A line plot (one panel).
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Title, drawn on top.
    pub title: String,
    /// Horizontal axis label, with unit.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Logarithmic y axis (decade ticks).
    pub log_y: bool,
    /// The same length per pixel on both axes (a drawing, e.g. a robot's
    /// layout): the ranges are widened to match; no clipping of outliers.
    /// Ignored with `log_y`.
    pub equal_aspect: bool,
    /// Show every point: no clipping of the y range at percentiles (which
    /// otherwise keeps a blown-up tail near a singularity from flattening
    /// the rest).
    pub full_range: bool,
    /// Labelled points (x, y, label), e.g. the located minima; labelled
    /// like [`Heatmap::markers`].
    pub markers: Vec<(f64, f64, String)>,
    /// Shaded x intervals, each set with its colour and legend entry (e.g.
    /// one per failing constraint), drawn in order.
    pub shading: Vec<Shading>,
    /// Vertical lines.
    pub x_marks: Vec<XMark>,
    /// Lines of text under the title (e.g. why something is not drawn).
    pub notes: Vec<String>,
}
