//! Shared plotting helpers for every PNG armloop writes (`report`, `reproduce`): plotters with
//! the bitmap backend, text in the DejaVu Sans font embedded in the binary (no system fonts or
//! fontconfig needed), one palette, and line/scatter charts with optional log axes.

use crate::error::ToolError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// The font family every chart uses (registered from the embedded DejaVu Sans).
pub const FONT: &str = "sans-serif";

/// Line colours, in series order.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

static FONT_ONCE: Once = Once::new();

/// Registers the embedded font under [`FONT`] (once per process).
pub fn ensure_font() {
    FONT_ONCE.call_once(|| {
        // The embedded file is a valid TTF; a failure would only mean charts without text.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// One named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// How the series are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Connected lines.
    Lines,
    /// One small dot per point (many points, e.g. per-cycle latencies).
    Dots,
}

/// A chart: title, axis labels, log axes, and how x tick labels are written.
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub x_log: bool,
    pub y_log: bool,
    pub style: Style,
    /// Formats an x tick value (default: the number).
    pub x_format: Option<&'a dyn Fn(&f64) -> String>,
    /// Pixel size.
    pub size: (u32, u32),
}

impl<'a> Chart<'a> {
    /// A 1200×700 line chart with linear axes.
    pub fn new(title: &'a str, x_label: &'a str, y_label: &'a str) -> Self {
        Self {
            title,
            x_label,
            y_label,
            x_log: false,
            y_log: false,
            style: Style::Lines,
            x_format: None,
            size: (1200, 700),
        }
    }
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> ToolError {
    ToolError::File {
        file: path.display().to_string(),
        reason: format!("cannot draw the plot: {e}"),
    }
}

/// The range of the finite values, widened a little; positive only on a log axis.
fn bounds(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else if hi > lo {
        let pad = (hi - lo) * 0.05;
        (lo - pad, hi + pad)
    } else {
        (lo - 1.0, hi + 1.0)
    }
}

/// Draws `series` into the PNG at `path`.
pub fn draw(path: &Path, chart: &Chart, series: &[Series]) -> Result<(), ToolError> {
    ensure_font();
    let (x0, x1) = bounds(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
        chart.x_log,
    );
    let (y0, y1) = bounds(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        chart.y_log,
    );
    let root = BitMapBackend::new(path, chart.size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(chart.title, (FONT, 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80);
    // Four coordinate combinations, one generic body.
    match (chart.x_log, chart.y_log) {
        (false, false) => {
            let c = builder
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| plot_err(path, e))?;
            body(path, c, chart, series)
        }
        (true, false) => {
            let c = builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(|e| plot_err(path, e))?;
            body(path, c, chart, series)
        }
        (false, true) => {
            let c = builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| plot_err(path, e))?;
            body(path, c, chart, series)
        }
        (true, true) => {
            let c = builder
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(|e| plot_err(path, e))?;
            body(path, c, chart, series)
        }
    }?;
    root.present().map_err(|e| plot_err(path, e))
}

fn body<'a, X, Y>(
    path: &Path,
    mut c: ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, Y>>,
    chart: &Chart,
    series: &[Series],
) -> Result<(), ToolError>
where
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let default_fmt = |v: &f64| format_number(*v);
    let x_fmt: &dyn Fn(&f64) -> String = chart.x_format.unwrap_or(&default_fmt);
    let y_fmt = |v: &f64| format_number(*v);
    c.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_label_formatter(x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (i, s) in series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| {
                x.is_finite()
                    && y.is_finite()
                    && (!chart.x_log || *x > 0.0)
                    && (!chart.y_log || *y > 0.0)
            })
            .collect();
        let legend = match chart.style {
            Style::Lines => c
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(|e| plot_err(path, e))?,
            Style::Dots => c
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 1, color.filled())))
                .map_err(|e| plot_err(path, e))?,
        };
        legend.label(s.name.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
        });
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// A short tick label: 3 significant digits, no trailing zeros.
pub fn format_number(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    let s = if !(1e-3..1e6).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The x position of percentile `p` (0..1) on HdrHistogram's percentile-distribution axis:
/// 1 / (1 − p), so 90 % → 10, 99 % → 100, 99.9 % → 1000.
pub fn percentile_x(p: f64) -> f64 {
    1.0 / (1.0 - p.min(1.0 - 1e-9))
}

/// Labels an x tick of that axis as a percentile ("99.9%").
pub fn percentile_label(x: &f64) -> String {
    let p = 100.0 * (1.0 - 1.0 / x.max(1.0));
    let digits = x.log10().round().max(0.0) as usize;
    let s = format!("{p:.*}", digits.saturating_sub(2));
    format!("{s}%")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_percentile_axis_maps_nines_to_decades() {
        assert!((percentile_x(0.9) - 10.0).abs() < 1e-9);
        assert!((percentile_x(0.999) - 1000.0).abs() < 1e-6);
        assert_eq!(percentile_label(&10.0), "90%");
        assert_eq!(percentile_label(&100.0), "99%");
        assert_eq!(percentile_label(&1000.0), "99.9%");
        assert_eq!(percentile_label(&10000.0), "99.99%");
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(format_number(20.0), "20");
        assert_eq!(format_number(1500.0), "1500");
        assert_eq!(format_number(2.5), "2.5");
        assert_eq!(format_number(0.0), "0");
    }

    #[test]
    fn a_chart_renders_text_without_system_fonts() {
        let dir = std::env::temp_dir().join(format!("armloop-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.png");
        let mut chart = Chart::new("title", "x", "y µs");
        chart.x_log = true;
        chart.y_log = true;
        chart.x_format = Some(&percentile_label);
        let s = Series {
            name: "a".to_string(),
            points: vec![(1.0, 10.0), (10.0, 20.0), (1000.0, 300.0)],
        };
        draw(&path, &chart, &[s]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
