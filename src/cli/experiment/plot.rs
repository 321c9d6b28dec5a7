//! PNG plots in the paper's style: means with 95 % confidence error bars, one line per variant,
//! and under them a panel of the failure rate. Drawn with plotters into a pixel buffer and
//! encoded with `image`; text uses the DejaVu Sans font embedded in the binary, so no system
//! font library is needed.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;
use thiserror::Error;

/// The embedded font (see assets/fonts/LICENSE-DejaVu.txt).
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// The family name the plots ask for.
const FAMILY: &str = "sans-serif";

/// Why a plot could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// plotters failed to draw.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The plot file.
        path: String,
        /// plotters' message.
        message: String,
    },
    /// The PNG could not be written.
    #[error("cannot write {path}")]
    Write {
        /// The plot file.
        path: String,
        /// The encoder's error.
        source: image::ImageError,
    },
}

/// One point of a series: `y` with its interval `lo..=hi` (equal to `y` for no error bar).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Point {
    /// Abscissa.
    pub x: f64,
    /// Ordinate (the mean).
    pub y: f64,
    /// Lower end of the error bar.
    pub lo: f64,
    /// Upper end of the error bar.
    pub hi: f64,
}

impl Point {
    /// A point without an error bar.
    pub fn bare(x: f64, y: f64) -> Point {
        Point { x, y, lo: y, hi: y }
    }
}

/// A line with markers (and error bars where its points have them).
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Colour index into the palette.
    pub color: usize,
    /// Points, in order of x.
    pub points: Vec<Point>,
}

/// One chart of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Axis label of y.
    pub y_label: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The lines.
    pub series: Vec<Series>,
}

/// A figure: panels stacked over one shared x axis (the first gets most of the height).
#[derive(Clone, Debug)]
pub struct Figure {
    /// Caption.
    pub title: String,
    /// Axis label of x.
    pub x_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

const PALETTE: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(110, 110, 110),
];

const WIDTH: u32 = 900;
const HEIGHT: u32 = 720;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font (checked by the tests below).
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// Draws `figure` to a PNG at `path`.
pub fn draw(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    register_font();
    let shown = path.display().to_string();
    let draw_error = |e: String| PlotError::Draw {
        path: shown.clone(),
        message: e,
    };
    let mut buffer = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(e.to_string()))?;
        let root = root
            .titled(&figure.title, (FAMILY, 22))
            .map_err(|e| draw_error(e.to_string()))?;
        // Panels with nothing to show (e.g. no n_min found anywhere) are left out.
        let panels: Vec<&Panel> = figure
            .panels
            .iter()
            .filter(|p| p.series.iter().any(|s| !s.points.is_empty()))
            .collect();
        let areas: Vec<_> = match panels.len() {
            0 => Vec::new(),
            1 => vec![root.clone()],
            n => {
                let (_, h) = root.dim_in_pixel();
                let first = h * 62 / 100;
                let (top, rest) = root.split_vertically(first);
                let mut areas = vec![top];
                areas.extend(rest.split_evenly((n - 1, 1)));
                areas
            }
        };
        let (x_lo, x_hi) = x_extent(figure);
        // A log axis is labelled at the data's own x values (plotters would pick powers of ten).
        let mut x_ticks: Vec<f64> = figure
            .panels
            .iter()
            .flat_map(|p| &p.series)
            .flat_map(|s| &s.points)
            .map(|p| p.x)
            .filter(|x| x.is_finite())
            .collect();
        x_ticks.sort_by(f64::total_cmp);
        x_ticks.dedup();
        for (i, (panel, area)) in panels.iter().copied().zip(&areas).enumerate() {
            let last = i + 1 == panels.len();
            let x_label = if last { figure.x_label.as_str() } else { "" };
            // A lower panel repeats the first one's legend unless it shows other lines.
            let legend = i == 0
                || panel
                    .series
                    .iter()
                    .any(|s| !figure.panels[0].series.iter().any(|t| t.label == s.label));
            let (y_lo, y_hi) = y_extent(panel);
            let result = match (figure.log_x, panel.log_y) {
                (false, false) => draw_panel(
                    area,
                    panel,
                    x_label,
                    legend,
                    RangedCoordf64::from(x_lo..x_hi),
                    RangedCoordf64::from(y_lo..y_hi),
                ),
                (true, false) => draw_panel(
                    area,
                    panel,
                    x_label,
                    legend,
                    (x_lo..x_hi).log_scale().with_key_points(x_ticks.clone()),
                    RangedCoordf64::from(y_lo..y_hi),
                ),
                (false, true) => draw_panel(
                    area,
                    panel,
                    x_label,
                    legend,
                    RangedCoordf64::from(x_lo..x_hi),
                    LogCoord::from((y_lo..y_hi).log_scale()),
                ),
                (true, true) => draw_panel(
                    area,
                    panel,
                    x_label,
                    legend,
                    (x_lo..x_hi).log_scale().with_key_points(x_ticks.clone()),
                    LogCoord::from((y_lo..y_hi).log_scale()),
                ),
            };
            result.map_err(draw_error)?;
        }
        root.present().map_err(|e| draw_error(e.to_string()))?;
    }
    let image = image::RgbImage::from_raw(WIDTH, HEIGHT, buffer).expect("buffer sized for it");
    image.save(path).map_err(|source| PlotError::Write {
        path: path.display().to_string(),
        source,
    })
}

/// The x range of all points, padded.
fn x_extent(figure: &Figure) -> (f64, f64) {
    let xs = figure
        .panels
        .iter()
        .flat_map(|p| &p.series)
        .flat_map(|s| &s.points)
        .map(|p| p.x)
        .filter(|x| x.is_finite());
    let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if lo > hi {
        return (0.0, 1.0);
    }
    if figure.log_x {
        (lo / 1.25, hi * 1.25)
    } else {
        let pad = ((hi - lo) * 0.05).max(0.5);
        (lo - pad, hi + pad)
    }
}

/// The y range of a panel's points and error bars, padded (from 0 on a linear axis).
fn y_extent(panel: &Panel) -> (f64, f64) {
    let ys = panel
        .series
        .iter()
        .flat_map(|s| &s.points)
        .flat_map(|p| [p.lo, p.y, p.hi])
        .filter(|y| y.is_finite() && (!panel.log_y || *y > 0.0));
    let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
    if lo > hi {
        return if panel.log_y { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if panel.log_y {
        (lo / 1.5, hi * 1.5)
    } else {
        (0.0, if hi > 0.0 { hi * 1.12 } else { 1.0 })
    }
}

/// A number as an axis label: no trailing zeros, thousands as plain digits.
fn label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        trim(format!("{v:.1}"))
    } else if a >= 1.0 {
        trim(format!("{v:.2}"))
    } else {
        trim(format!("{v:.3}"))
    }
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn draw_panel<X, Y>(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
    x_label: &str,
    legend: bool,
    x: X,
    y: Y,
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(if x_label.is_empty() { 28 } else { 48 })
        .y_label_area_size(72)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&|v| label(*v))
        .y_label_formatter(&|v| label(*v))
        .axis_desc_style((FAMILY, 16))
        .label_style((FAMILY, 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for series in &panel.series {
        let color = PALETTE[series.color % PALETTE.len()];
        let points: Vec<Point> = series
            .points
            .iter()
            .copied()
            .filter(|p| p.y.is_finite() && (!panel.log_y || p.y > 0.0))
            .collect();
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p.x, p.y)),
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(series.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(2))
            });
        chart
            .draw_series(points.iter().filter(|p| p.hi > p.lo).map(|p| {
                ErrorBar::new_vertical(
                    p.x,
                    p.lo.max(f64::MIN_POSITIVE),
                    p.y,
                    p.hi,
                    color.stroke_width(1),
                    10,
                )
            }))
            .map_err(e)?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p.x, p.y), 4, color.filled())),
            )
            .map_err(e)?;
    }
    if !legend {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_short() {
        assert_eq!(label(16000.0), "16000");
        assert_eq!(label(1.5), "1.5");
        assert_eq!(label(0.25), "0.25");
        assert_eq!(label(12.0), "12");
    }

    #[test]
    fn draws_a_figure() {
        let dir = std::env::temp_dir().join(format!("swarmcade-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.png");
        let series = |label: &str, color, k: f64| Series {
            label: label.into(),
            color,
            points: (1..=4)
                .map(|i| {
                    let x = 1000.0 * 2f64.powi(i);
                    Point {
                        x,
                        y: k * x / 100.0,
                        lo: k * x / 120.0,
                        hi: k * x / 80.0,
                    }
                })
                .collect(),
        };
        let figure = Figure {
            title: "test".into(),
            x_label: "drones".into(),
            log_x: true,
            panels: vec![
                Panel {
                    y_label: "ms".into(),
                    log_y: true,
                    series: vec![series("a", 0, 1.0), series("b", 1, 2.0)],
                },
                Panel {
                    y_label: "failures".into(),
                    log_y: false,
                    series: vec![series("a", 0, 0.001)],
                },
            ],
        };
        draw(&figure, &path).unwrap();
        let png = image::open(&path).unwrap().to_rgb8();
        assert_eq!(png.dimensions(), (WIDTH, HEIGHT));
        // Something other than white was drawn: text, axes and lines.
        let inked = png.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(inked > 5000, "{inked}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
