//! The figure functions. Each validates its data, then draws the same picture on an SVG
//! and a PNG backend through one generic `Plot::draw`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use super::{
    FieldGrid, FigureFiles, GoverningMap, Marginals, OperationTrace, PathOverlay, ProfileBand,
    ProfileSequence, ReportError, ReportSettings,
};
use crate::stats;

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

const FONT: &str = "sans-serif";
const TITLE_PT: f64 = 26.0;
const DESC_PT: f64 = 20.0;
const TICK_PT: f64 = 17.0;
/// Pixels reserved for the colour bar (and the categorical key) right of a map.
const SIDE_PANEL_PX: u32 = 130;
/// Series colours (Tableau 10): distinguishable, also for colour-blind readers.
const CATEGORY: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(214, 39, 40),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];
const PATH_COLOR: RGBColor = RGBColor(228, 26, 28);
const MISSING_COLOR: RGBColor = RGBColor(221, 221, 221);
/// Isolines drawn over each map: levels at 1/8 … 7/8 of the value range.
const CONTOUR_LEVELS: usize = 8;
const STAR_COLOR: RGBColor = RGBColor(255, 70, 200);

/// The drawing code of one figure, generic over the backend.
trait Plot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Fails with a clear message when plotters finds no sans-serif font (font-kit looks it
/// up through fontconfig, e.g. DejaVu Sans under /usr/share/fonts).
pub fn check_font() -> Result<(), ReportError> {
    let font: FontDesc = (FONT, DESC_PT).into_font();
    font.box_size("Eμ ± σ 0123456789 km")
        .map(|_| ())
        .map_err(|e| ReportError::Font {
            message: format!("font family `{FONT}`: {e}"),
        })
}

fn render(
    dir: &Path,
    stem: &str,
    s: &ReportSettings,
    plot: &impl Plot,
) -> Result<FigureFiles, ReportError> {
    check_font()?;
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let size = (s.width_px.max(200), s.height_px.max(150));
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        plot.draw(&root).map_err(|e| draw_error(&svg, e))?;
        root.present().map_err(|e| draw_error(&svg, e))?;
    }
    let png = dir.join(format!("{stem}.png"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        plot.draw(&root).map_err(|e| draw_error(&png, e))?;
        root.present().map_err(|e| draw_error(&png, e))?;
    }
    Ok(FigureFiles { svg, png })
}

fn draw_error<E: std::error::Error + Send + Sync>(
    path: &Path,
    e: DrawingAreaErrorKind<E>,
) -> ReportError {
    // A font that fails only mid-figure lands here too; `check_font` runs first, so a
    // missing font is reported as `ReportError::Font` before any drawing starts.
    ReportError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

// ---------------------------------------------------------------- validation helpers

fn invalid(figure: &'static str, field: impl Into<String>, message: String) -> ReportError {
    ReportError::InvalidData {
        figure,
        field: field.into(),
        message,
    }
}

fn check_axis(
    figure: &'static str,
    field: &str,
    v: &[f64],
    min_len: usize,
) -> Result<(), ReportError> {
    if v.len() < min_len {
        return Err(invalid(
            figure,
            field,
            format!("needs at least {min_len} values, has {}", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(invalid(
            figure,
            format!("{field}[{i}]"),
            format!("value {} is not finite", v[i]),
        ));
    }
    if let Some(i) = v.windows(2).position(|w| w[1] <= w[0]) {
        return Err(invalid(
            figure,
            format!("{field}[{}]", i + 1),
            format!("values must ascend, {} follows {}", v[i + 1], v[i]),
        ));
    }
    Ok(())
}

fn check_series(
    figure: &'static str,
    field: &str,
    v: &[f64],
    len: usize,
) -> Result<(), ReportError> {
    if v.len() != len {
        return Err(invalid(
            figure,
            field,
            format!("has {} values, the y grid has {len}", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(invalid(
            figure,
            format!("{field}[{i}]"),
            format!("value {} is not finite", v[i]),
        ));
    }
    Ok(())
}

fn check_grid<T>(
    figure: &'static str,
    sx: &[f64],
    sy: &[f64],
    rows: &[Vec<T>],
    rows_name: &str,
) -> Result<(), ReportError> {
    check_axis(figure, "sx_mn_per_m", sx, 1)?;
    check_axis(figure, "sy_mn_per_m", sy, 1)?;
    if rows.len() != sy.len() {
        return Err(invalid(
            figure,
            rows_name,
            format!(
                "has {} rows, sy_mn_per_m has {} values",
                rows.len(),
                sy.len()
            ),
        ));
    }
    if let Some(iy) = rows.iter().position(|r| r.len() != sx.len()) {
        return Err(invalid(
            figure,
            format!("{rows_name}[{iy}]"),
            format!(
                "has {} values, sx_mn_per_m has {}",
                rows[iy].len(),
                sx.len()
            ),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------- layout helpers

/// (lo, hi) of the finite values, widened by `pad` of the span (or ±1 for a constant).
fn padded_range<'a>(values: impl IntoIterator<Item = &'a f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(1.0) {
        let d = (lo.abs() * 0.05).max(1.0);
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

/// Decimals that tell ticks about span/8 apart from each other.
fn decimals_for(span: f64) -> usize {
    let step = span.abs() / 8.0;
    if step.is_nan() || step <= 0.0 || step >= 1.0 {
        0
    } else {
        ((-step.log10()).ceil() as usize).min(6)
    }
}

/// Cell edges around ascending grid coordinates: midpoints between neighbours, the outer
/// cells as wide as their neighbour (±5 % of the value for a single point). The
/// coordinates are stiffnesses, so the first edge never goes below 0 (a coarse 2×2 grid
/// would otherwise put negative stiffness on the axes).
fn cell_edges(c: &[f64]) -> Vec<f64> {
    let low = |e: f64| if c[0] >= 0.0 { e.max(0.0) } else { e };
    match c.len() {
        0 => Vec::new(),
        1 => {
            let d = (c[0].abs() * 0.05).max(0.5);
            vec![low(c[0] - d), c[0] + d]
        }
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(low(c[0] - 0.5 * (c[1] - c[0])));
            e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    }
}

/// `v` with `decimals` places, and no "-0.00" for a value that rounds to zero.
fn fixed(v: f64, decimals: usize) -> String {
    let text = format!("{v:.decimals$}");
    if text.starts_with('-') && text[1..].chars().all(|c| c == '0' || c == '.') {
        text[1..].to_owned()
    } else {
        text
    }
}

fn viridis(t: f64) -> RGBColor {
    ViridisRGB::get_color(t.clamp(0.0, 1.0))
}

/// Curve colours by distance: viridis without its pale yellow end, which vanishes on white.
fn distance_ramp(t: f64) -> RGBColor {
    viridis(0.88 * t.clamp(0.0, 1.0))
}

fn font(pt: f64) -> TextStyle<'static> {
    (FONT, pt).into_font().color(&BLACK)
}

/// A vertical colour bar with its own axis (labelled `label`) on the right.
#[allow(clippy::too_many_arguments)]
fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    slices: usize,
    top_px: u32,
    bottom_px: u32,
    color: impl Fn(f64) -> RGBColor,
) -> DrawResult<DB> {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let slices = slices.max(2);
    // A bar about 28 px wide at the left of the panel, its axis labels right of it.
    let (w, _) = area.dim_in_pixel();
    let mut chart = ChartBuilder::on(area)
        .margin_top(top_px)
        .margin_bottom(bottom_px)
        .margin_left(8)
        .margin_right(w.saturating_sub(8 + 28 + SIDE_PANEL_PX - 40).max(4))
        .right_y_label_area_size(SIDE_PANEL_PX - 40)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    let d = decimals_for(hi - lo);
    let fmt = move |v: &f64| fixed(*v, d);
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_labels(8)
        .y_label_formatter(&fmt)
        .label_style(font(TICK_PT))
        .axis_desc_style(font(DESC_PT))
        .draw()?;
    chart.draw_series((0..slices).map(|i| {
        let a = lo + (hi - lo) * i as f64 / slices as f64;
        let b = lo + (hi - lo) * (i + 1) as f64 / slices as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            color((i as f64 + 0.5) / slices as f64).filled(),
        )
    }))?;
    Ok(())
}

/// A five-pointed star of outer radius `r` px centred on the element's anchor.
fn star_points(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let rad = if k % 2 == 0 { r } else { 0.42 * r };
            let ang = std::f64::consts::PI * (0.5 + k as f64 / 5.0);
            (
                (rad * ang.cos()).round() as i32,
                (-rad * ang.sin()).round() as i32,
            )
        })
        .collect()
}

// ---------------------------------------------------------------- Fig. 7

struct OperationPlot<'a> {
    d: &'a OperationTrace,
}

/// Fig. 7: the operation realization as a step plot, state vs distance covered (km).
/// Writes `dir/{stem}.svg` and `dir/{stem}.png`; the step curve is one polyline.
pub fn plot_operation_trace(
    dir: &Path,
    stem: &str,
    d: &OperationTrace,
    s: &ReportSettings,
) -> Result<FigureFiles, ReportError> {
    const FIG: &str = "operation trace";
    if d.runs.is_empty() {
        return Err(invalid(FIG, "runs", "is empty".to_owned()));
    }
    let mut prev_end = f64::NEG_INFINITY;
    for (i, &(_, a, b)) in d.runs.iter().enumerate() {
        if !a.is_finite() || !b.is_finite() || b < a {
            return Err(invalid(
                FIG,
                format!("runs[{i}]"),
                format!("start {a} km and end {b} km must be finite with end ≥ start"),
            ));
        }
        if a < prev_end - 1e-9 * prev_end.abs().max(1.0) {
            return Err(invalid(
                FIG,
                format!("runs[{i}]"),
                format!("starts at {a} km, before the previous run ends at {prev_end} km"),
            ));
        }
        prev_end = b;
    }
    render(dir, stem, s, &OperationPlot { d })
}

impl Plot for OperationPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.d;
        root.fill(&WHITE)?;
        let states = d.states.iter().copied().chain(d.runs.iter().map(|r| r.0));
        let (smin, smax) = states.fold((u32::MAX, 0), |(a, b), v| (a.min(v), b.max(v)));
        let x0 = d.runs[0].1;
        let x1 = d.runs[d.runs.len() - 1].2;
        let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
        let y_range = (smin as i32 - 1)..(smax as i32 + 1);
        let n_states = (smax - smin) as usize + 3;
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Operation realization: state vs distance covered",
                font(TITLE_PT),
            )
            .margin(14)
            .x_label_area_size(55)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y_range)?;
        let fmt_x = |v: &f64| format!("{v:.0}");
        let fmt_y = move |v: &i32| {
            if *v >= smin as i32 && *v <= smax as i32 {
                v.to_string()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .x_desc("distance covered (km)")
            .y_desc("state (directed run on a line)")
            .x_label_formatter(&fmt_x)
            .y_labels(n_states.min(25))
            .y_label_formatter(&fmt_y)
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.12))
            .label_style(font(TICK_PT))
            .axis_desc_style(font(DESC_PT))
            .draw()?;
        let steps = d
            .runs
            .iter()
            .flat_map(|&(st, a, b)| [(a, st as i32), (b, st as i32)]);
        chart.draw_series(LineSeries::new(steps, CATEGORY[0].stroke_width(2)))?;
        Ok(())
    }
}

// ---------------------------------------------------------------- Fig. 8

/// Indices of the profiles Fig. 8 draws out of `n`: every k-th with k the smallest step
/// that keeps at most `max` curves, always including the first and the last.
pub fn selected_steps(n: usize, max: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let max = max.max(2);
    if n <= max {
        return (0..n).collect();
    }
    // The last profile is added on top of the every-k-th ones, so leave room for it.
    let k = (n - 1).div_ceil(max - 1);
    let mut v: Vec<usize> = (0..n).step_by(k).collect();
    if v.last() != Some(&(n - 1)) {
        if v.len() >= max {
            v.pop();
        }
        v.push(n - 1);
    }
    v
}

struct SequencePlot<'a> {
    d: &'a ProfileSequence,
    pick: Vec<usize>,
    s: &'a ReportSettings,
}

/// Fig. 8: every k-th worn profile of one realization, coloured by distance (colour bar
/// in km), and below the radius decrement z₀ − z against the first profile, where the
/// worn regions of tread and flange stand out. With m profiles drawn the SVG holds m + (m − 1)
/// data polylines.
pub fn plot_profile_sequence(
    dir: &Path,
    stem: &str,
    d: &ProfileSequence,
    s: &ReportSettings,
) -> Result<FigureFiles, ReportError> {
    const FIG: &str = "profile sequence";
    check_axis(FIG, "y_mm", &d.y_mm, 2)?;
    if d.steps.is_empty() {
        return Err(invalid(FIG, "steps", "is empty".to_owned()));
    }
    for (i, (km, z)) in d.steps.iter().enumerate() {
        if !km.is_finite() {
            return Err(invalid(
                FIG,
                format!("steps[{i}].0"),
                format!("distance {km} km is not finite"),
            ));
        }
        check_series(FIG, &format!("steps[{i}].1"), z, d.y_mm.len())?;
    }
    if let Some(i) = d.steps.windows(2).position(|w| w[1].0 < w[0].0) {
        return Err(invalid(
            FIG,
            format!("steps[{}].0", i + 1),
            format!(
                "distances must not decrease, {} km follows {} km",
                d.steps[i + 1].0,
                d.steps[i].0
            ),
        ));
    }
    let pick = selected_steps(d.steps.len(), s.max_profiles);
    render(dir, stem, s, &SequencePlot { d, pick, s })
}

impl Plot for SequencePlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.d;
        root.fill(&WHITE)?;
        let (w, h) = root.dim_in_pixel();
        let (plots, bar) = root.split_horizontally(w.saturating_sub(SIDE_PANEL_PX));
        let (top, bottom) = plots.split_vertically((h as f64 * 0.58) as u32);
        let km0 = d.steps[0].0;
        let km1 = d.steps[d.steps.len() - 1].0;
        let span = (km1 - km0).max(f64::MIN_POSITIVE);
        let color_of = |km: f64| distance_ramp(if km1 > km0 { (km - km0) / span } else { 0.0 });
        let (y0, y1) = (d.y_mm[0], d.y_mm[d.y_mm.len() - 1]);
        let k = if self.pick.len() > 1 {
            self.pick[1] - self.pick[0]
        } else {
            1
        };
        let wheel = if d.wheel.is_empty() {
            String::new()
        } else {
            format!(", {}", d.wheel)
        };
        let title = if k == 1 {
            format!("Worn profiles{wheel}: all {} steps", d.steps.len())
        } else {
            format!(
                "Worn profiles{wheel}: every {} of {} steps",
                ordinal(k),
                d.steps.len()
            )
        };

        let (z_lo, z_hi) = padded_range(self.pick.iter().flat_map(|&i| d.steps[i].1.iter()), 0.05);
        // A long wheel label shrinks the title rather than clipping it.
        let title_pt = (TITLE_PT * 52.0 / title.chars().count() as f64).clamp(16.0, TITLE_PT);
        let mut upper = ChartBuilder::on(&top)
            .caption(title, font(title_pt))
            .margin(10)
            .margin_bottom(4)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(y0..y1, z_lo..z_hi)?;
        let dz = decimals_for(z_hi - z_lo);
        let fmt_z = move |v: &f64| fixed(*v, dz);
        let dy = decimals_for(y1 - y0);
        let fmt_y = move |v: &f64| fixed(*v, dy);
        upper
            .configure_mesh()
            .y_desc("wheel profile r or z (mm)")
            .x_label_formatter(&fmt_y)
            .y_label_formatter(&fmt_z)
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.1))
            .label_style(font(TICK_PT))
            .axis_desc_style(font(DESC_PT))
            .draw()?;
        for &i in &self.pick {
            let (km, z) = &d.steps[i];
            let pts = d.y_mm.iter().copied().zip(z.iter().copied());
            upper.draw_series(LineSeries::new(pts, color_of(*km).stroke_width(2)))?;
        }

        let z_ref = &d.steps[0].1;
        let decrement = |i: usize| -> Vec<f64> {
            z_ref
                .iter()
                .zip(&d.steps[i].1)
                .map(|(a, b)| a - b)
                .collect()
        };
        let worn: Vec<(usize, Vec<f64>)> = self
            .pick
            .iter()
            .skip(1)
            .map(|&i| (i, decrement(i)))
            .collect();
        let (r_lo, r_hi) =
            padded_range(worn.iter().flat_map(|(_, v)| v.iter()).chain([&0.0]), 0.08);
        let mut lower = ChartBuilder::on(&bottom)
            .margin(10)
            .margin_top(4)
            .x_label_area_size(55)
            .y_label_area_size(70)
            .build_cartesian_2d(y0..y1, r_lo..r_hi)?;
        let dr = decimals_for(r_hi - r_lo);
        let fmt_r = move |v: &f64| fixed(*v, dr);
        lower
            .configure_mesh()
            .x_desc("lateral coordinate y on the wheel (mm), flange side negative")
            .y_desc("radius decrement (mm)")
            .x_label_formatter(&fmt_y)
            .y_label_formatter(&fmt_r)
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.1))
            .label_style(font(TICK_PT))
            .axis_desc_style(font(DESC_PT))
            .draw()?;
        if worn.is_empty() {
            lower.draw_series(std::iter::once(Text::new(
                "only one profile: no wear to show",
                (y0 + 0.05 * (y1 - y0), 0.5 * (r_lo + r_hi)),
                font(DESC_PT),
            )))?;
        }
        for (i, r) in &worn {
            let pts = d.y_mm.iter().copied().zip(r.iter().copied());
            lower.draw_series(LineSeries::new(
                pts,
                color_of(d.steps[*i].0).stroke_width(2),
            ))?;
        }
        draw_colorbar(
            &bar,
            km0,
            km1,
            "distance covered (km)",
            self.s.colorbar_slices,
            50,
            65,
            distance_ramp,
        )
    }
}

fn ordinal(k: usize) -> String {
    let suffix = match (k % 10, k % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{k}{suffix}")
}

// ---------------------------------------------------------------- Fig. 9

struct BandPlot<'a> {
    d: &'a ProfileBand,
    mean: Vec<f64>,
    sd: Vec<f64>,
}

/// Fig. 9: profile realizations (thin grey), their point-wise mean (bold) and the
/// mean ± σ band; below, each realization minus the mean with the ±σ band. With n
/// realizations the SVG holds 2n + 1 data polylines and 2 band polygons.
pub fn plot_profile_band(
    dir: &Path,
    stem: &str,
    d: &ProfileBand,
    s: &ReportSettings,
) -> Result<FigureFiles, ReportError> {
    const FIG: &str = "profile band";
    check_axis(FIG, "y_mm", &d.y_mm, 2)?;
    if d.realizations.is_empty() {
        return Err(invalid(FIG, "realizations", "is empty".to_owned()));
    }
    for (i, z) in d.realizations.iter().enumerate() {
        check_series(FIG, &format!("realizations[{i}]"), z, d.y_mm.len())?;
    }
    let refs: Vec<&[f64]> = d.realizations.iter().map(Vec::as_slice).collect();
    let (mean, sd) = stats::pointwise_mean_deviation(&refs);
    render(dir, stem, s, &BandPlot { d, mean, sd })
}

impl Plot for BandPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.d;
        root.fill(&WHITE)?;
        let (_, h) = root.dim_in_pixel();
        let (top, bottom) = root.split_vertically((h as f64 * 0.62) as u32);
        let (y0, y1) = (d.y_mm[0], d.y_mm[d.y_mm.len() - 1]);
        let dy = decimals_for(y1 - y0);
        let fmt_y = move |v: &f64| fixed(*v, dy);
        let grey = RGBColor(120, 120, 120).mix(0.55);
        let band_color = CATEGORY[0].mix(0.28);
        let mean_color = CATEGORY[0];

        let (z_lo, z_hi) = padded_range(d.realizations.iter().flatten(), 0.05);
        let mut upper = ChartBuilder::on(&top)
            .caption(
                format!(
                    "Profile realizations after {:.0} km (n = {})",
                    d.distance_km,
                    d.realizations.len()
                ),
                font(TITLE_PT),
            )
            .margin(10)
            .margin_bottom(4)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(y0..y1, z_lo..z_hi)?;
        let dz = decimals_for(z_hi - z_lo);
        let fmt_z = move |v: &f64| fixed(*v, dz);
        upper
            .configure_mesh()
            .y_desc("wheel profile r or z (mm)")
            .x_label_formatter(&fmt_y)
            .y_label_formatter(&fmt_z)
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.1))
            .label_style(font(TICK_PT))
            .axis_desc_style(font(DESC_PT))
            .draw()?;
        let band: Vec<(f64, f64)> = d
            .y_mm
            .iter()
            .zip(self.mean.iter().zip(&self.sd))
            .map(|(&y, (&m, &s))| (y, m + s))
            .chain(
                d.y_mm
                    .iter()
                    .zip(self.mean.iter().zip(&self.sd))
                    .rev()
                    .map(|(&y, (&m, &s))| (y, m - s)),
            )
            .collect();
        upper
            .draw_series(std::iter::once(Polygon::new(band, band_color.filled())))?
            .label("mean ± σ")
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 20, y + 6)], band_color.filled())
            });
        for (i, z) in d.realizations.iter().enumerate() {
            let pts = d.y_mm.iter().copied().zip(z.iter().copied());
            let anno = upper.draw_series(LineSeries::new(pts, grey.stroke_width(1)))?;
            if i == 0 {
                anno.label(format!("realizations ({})", d.realizations.len()))
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], grey.stroke_width(1))
                    });
            }
        }
        let pts = d.y_mm.iter().copied().zip(self.mean.iter().copied());
        upper
            .draw_series(LineSeries::new(pts, mean_color.stroke_width(3)))?
            .label("mean")
            .legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], mean_color.stroke_width(3))
            });
        upper
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(font(TICK_PT))
            .draw()?;

        let dev: Vec<Vec<f64>> = d
            .realizations
            .iter()
            .map(|z| z.iter().zip(&self.mean).map(|(a, m)| a - m).collect())
            .collect();
        let (e_lo, e_hi) = padded_range(dev.iter().flatten().chain(self.sd.iter()), 0.08);
        let e_hi = e_hi.max(-e_lo);
        let e_lo = -e_hi;
        let mut lower = ChartBuilder::on(&bottom)
            .margin(10)
            .margin_top(4)
            .x_label_area_size(55)
            .y_label_area_size(70)
            .build_cartesian_2d(y0..y1, e_lo..e_hi)?;
        let de = decimals_for(e_hi - e_lo);
        let fmt_e = move |v: &f64| fixed(*v, de);
        lower
            .configure_mesh()
            .x_desc("lateral coordinate y on the wheel (mm), flange side negative")
            .y_desc("z − mean (mm)")
            .x_label_formatter(&fmt_y)
            .y_label_formatter(&fmt_e)
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.1))
            .label_style(font(TICK_PT))
            .axis_desc_style(font(DESC_PT))
            .draw()?;
        let sband: Vec<(f64, f64)> = d
            .y_mm
            .iter()
            .zip(&self.sd)
            .map(|(&y, &s)| (y, s))
            .chain(d.y_mm.iter().zip(&self.sd).rev().map(|(&y, &s)| (y, -s)))
            .collect();
        lower.draw_series(std::iter::once(Polygon::new(sband, band_color.filled())))?;
        for r in &dev {
            let pts = d.y_mm.iter().copied().zip(r.iter().copied());
            lower.draw_series(LineSeries::new(pts, grey.stroke_width(1)))?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------- Fig. 10 maps

/// Which field a map shows; sets title and colour-bar label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldQuantity {
    /// M(s) = Eμ(s), km.
    Mean,
    /// D(s) = Dμ(s), km.
    Deviation,
}

impl FieldQuantity {
    fn title(self) -> &'static str {
        match self {
            Self::Mean => "Expected mileage M(s) = Eμ(s)",
            Self::Deviation => "Mileage deviation D(s) = Dμ(s)",
        }
    }
    fn bar_label(self) -> &'static str {
        match self {
            Self::Mean => "Eμ (km)",
            Self::Deviation => "Dμ (km)",
        }
    }
}

struct MapPlot<'a> {
    d: &'a FieldGrid,
    q: FieldQuantity,
    ov: &'a PathOverlay,
    s: &'a ReportSettings,
}

fn check_overlay(figure: &'static str, ov: &PathOverlay) -> Result<(), ReportError> {
    if let Some(i) = ov
        .path
        .iter()
        .position(|p| !p.0.is_finite() || !p.1.is_finite())
    {
        return Err(invalid(
            figure,
            format!("overlay.path[{i}]"),
            format!(
                "point ({}, {}) MN/m is not finite",
                ov.path[i].0, ov.path[i].1
            ),
        ));
    }
    if let Some(p) = ov.optimum
        && (!p.0.is_finite() || !p.1.is_finite())
    {
        return Err(invalid(
            figure,
            "overlay.optimum",
            format!("point ({}, {}) MN/m is not finite", p.0, p.1),
        ));
    }
    Ok(())
}

/// Fig. 10: heat map of Eμ or Dμ over (s_x, s_y) in MN/m with a colour bar in km, the
/// optimisation path as a polyline with markers and the optimum as a star. One `<rect>`
/// per grid cell; the path is the only data polyline.
pub fn plot_field_map(
    dir: &Path,
    stem: &str,
    d: &FieldGrid,
    q: FieldQuantity,
    ov: &PathOverlay,
    s: &ReportSettings,
) -> Result<FigureFiles, ReportError> {
    const FIG: &str = "field map";
    check_grid(FIG, &d.sx_mn_per_m, &d.sy_mn_per_m, &d.values, "values")?;
    if !d.values.iter().flatten().any(|v| v.is_finite()) {
        return Err(invalid(FIG, "values", "holds no finite value".to_owned()));
    }
    if let Some((iy, ix)) = d
        .values
        .iter()
        .enumerate()
        .find_map(|(iy, r)| r.iter().position(|v| v.is_infinite()).map(|ix| (iy, ix)))
    {
        return Err(invalid(
            FIG,
            format!("values[{iy}][{ix}]"),
            format!(
                "value {} is infinite (use NaN for a missing point)",
                d.values[iy][ix]
            ),
        ));
    }
    check_overlay(FIG, ov)?;
    render(dir, stem, s, &MapPlot { d, q, ov, s })
}

/// Line segments of the isoline `v = level` through the grid points (marching squares on
/// each 2×2 block of finite values; a saddle is resolved by the block's mean value).
fn contour_segments(x: &[f64], y: &[f64], v: &[Vec<f64>], level: f64) -> Vec<[(f64, f64); 2]> {
    let mut out = Vec::new();
    for iy in 0..y.len().saturating_sub(1) {
        for ix in 0..x.len().saturating_sub(1) {
            // Corners counter-clockwise from (ix, iy); edge k joins corner k and k + 1.
            let c = [(ix, iy), (ix + 1, iy), (ix + 1, iy + 1), (ix, iy + 1)];
            let val = c.map(|(i, j)| v[j][i]);
            if val.iter().any(|a| !a.is_finite()) {
                continue;
            }
            let above = val.map(|a| a >= level);
            let cross: Vec<Option<(f64, f64)>> = (0..4)
                .map(|k| {
                    let m = (k + 1) % 4;
                    (above[k] != above[m]).then(|| {
                        let t = (level - val[k]) / (val[m] - val[k]);
                        let (pk, pm) = ((x[c[k].0], y[c[k].1]), (x[c[m].0], y[c[m].1]));
                        (pk.0 + t * (pm.0 - pk.0), pk.1 + t * (pm.1 - pk.1))
                    })
                })
                .collect();
            let pts: Vec<(f64, f64)> = cross.iter().flatten().copied().collect();
            match pts.len() {
                2 => out.push([pts[0], pts[1]]),
                4 => {
                    let centre_above = val.iter().sum::<f64>() / 4.0 >= level;
                    let e = |k: usize| cross[k].unwrap_or_default();
                    if centre_above == above[0] {
                        out.push([e(0), e(1)]);
                        out.push([e(2), e(3)]);
                    } else {
                        out.push([e(3), e(0)]);
                        out.push([e(1), e(2)]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Map frame around grid cells and overlay points.
#[allow(clippy::type_complexity)]
fn map_ranges(
    sx: &[f64],
    sy: &[f64],
    ov: &PathOverlay,
) -> ((f64, f64), (f64, f64), Vec<f64>, Vec<f64>) {
    let ex = cell_edges(sx);
    let ey = cell_edges(sy);
    let pts = ov.path.iter().chain(ov.optimum.iter());
    let (mut x0, mut x1) = (ex[0], ex[ex.len() - 1]);
    let (mut y0, mut y1) = (ey[0], ey[ey.len() - 1]);
    for p in pts {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    ((x0, x1), (y0, y1), ex, ey)
}

fn configure_map_mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    xr: (f64, f64),
    yr: (f64, f64),
) -> DrawResult<DB> {
    let dx = decimals_for(xr.1 - xr.0);
    let dy = decimals_for(yr.1 - yr.0);
    let fx = move |v: &f64| fixed(*v, dx);
    let fy = move |v: &f64| fixed(*v, dy);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("longitudinal guidance stiffness s_x (MN/m)")
        .y_desc("lateral guidance stiffness s_y (MN/m)")
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(font(TICK_PT))
        .axis_desc_style(font(DESC_PT))
        .draw()
}

impl Plot for MapPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.d;
        root.fill(&WHITE)?;
        let (w, _) = root.dim_in_pixel();
        let (main, bar) = root.split_horizontally(w.saturating_sub(SIDE_PANEL_PX));
        let (xr, yr, ex, ey) = map_ranges(&d.sx_mn_per_m, &d.sy_mn_per_m, self.ov);
        let finite = d.values.iter().flatten().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        let t_of = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
        let mut chart = ChartBuilder::on(&main)
            .caption(self.q.title(), font(TITLE_PT))
            .margin(14)
            .x_label_area_size(55)
            .y_label_area_size(75)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        configure_map_mesh(&mut chart, xr, yr)?;
        let any_missing = d.values.iter().flatten().any(|v| v.is_nan());
        let cells = d.values.iter().enumerate().flat_map(|(iy, row)| {
            let (ex, ey) = (&ex, &ey);
            row.iter().enumerate().map(move |(ix, &v)| {
                let c = if v.is_finite() {
                    viridis(t_of(v))
                } else {
                    MISSING_COLOR
                };
                Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], c.filled())
            })
        });
        chart.draw_series(cells)?;
        // Isolines at the colour-bar ticks' spacing make the shape of the field readable
        // where neighbouring cell colours are close.
        let contour_color = BLACK.mix(0.45);
        for k in 1..CONTOUR_LEVELS {
            let level = lo + (hi - lo) * k as f64 / CONTOUR_LEVELS as f64;
            let segs = contour_segments(&d.sx_mn_per_m, &d.sy_mn_per_m, &d.values, level);
            chart.draw_series(
                segs.into_iter()
                    .map(|seg| PathElement::new(seg, contour_color.stroke_width(1))),
            )?;
        }
        let n_cells = d.sx_mn_per_m.len() * d.sy_mn_per_m.len();
        if n_cells <= self.s.max_labelled_cells {
            let dv = decimals_for(hi - lo);
            let labels = d.values.iter().enumerate().flat_map(|(iy, row)| {
                let sx = &d.sx_mn_per_m;
                let sy = &d.sy_mn_per_m;
                row.iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(move |(ix, &v)| {
                        let c: &'static RGBColor = if t_of(v) < 0.6 { &WHITE } else { &BLACK };
                        let style = font(TICK_PT - 1.0).color(c).pos(
                            plotters::style::text_anchor::Pos::new(
                                plotters::style::text_anchor::HPos::Center,
                                plotters::style::text_anchor::VPos::Center,
                            ),
                        );
                        Text::new(fixed(v, dv), (sx[ix], sy[iy]), style)
                    })
            });
            chart.draw_series(labels)?;
        }
        if self.ov.path.len() >= 2 {
            chart.draw_series(LineSeries::new(
                self.ov.path.iter().copied(),
                PATH_COLOR.stroke_width(2),
            ))?;
        }
        chart.draw_series(self.ov.path.iter().map(|&p| {
            EmptyElement::at(p)
                + Circle::new((0, 0), 5, PATH_COLOR.filled())
                + Circle::new((0, 0), 5, WHITE.stroke_width(1))
        }))?;
        if let Some(p) = self.ov.optimum {
            chart.draw_series(std::iter::once(
                EmptyElement::at(p)
                    + Polygon::new(star_points(13.0), BLACK.filled())
                    + Polygon::new(star_points(10.0), STAR_COLOR.filled()),
            ))?;
        }
        // The key sits under the colour bar, outside the map, so it hides no cell.
        let (_, h) = bar.dim_in_pixel();
        let (bar, key) = bar.split_vertically((h as f64 * 0.62) as u32);
        let left = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        );
        let mut y = 20;
        if !self.ov.path.is_empty() {
            key.draw(&PathElement::new(
                [(8, y), (36, y)],
                PATH_COLOR.stroke_width(2),
            ))?;
            key.draw(&Circle::new((22, y), 5, PATH_COLOR.filled()))?;
            key.draw(&Text::new("path", (44, y), font(TICK_PT).pos(left)))?;
            y += 30;
        }
        if self.ov.optimum.is_some() {
            let star: Vec<(i32, i32)> = star_points(10.0)
                .into_iter()
                .map(|(a, b)| (a + 22, b + y))
                .collect();
            key.draw(&Polygon::new(star, STAR_COLOR.filled()))?;
            key.draw(&Text::new("optimum s*", (44, y), font(TICK_PT).pos(left)))?;
            y += 30;
        }
        if any_missing {
            key.draw(&Rectangle::new(
                [(12, y - 9), (32, y + 9)],
                MISSING_COLOR.filled(),
            ))?;
            key.draw(&Text::new("no data", (44, y), font(TICK_PT).pos(left)))?;
        }
        draw_colorbar(
            &bar,
            lo,
            hi,
            self.q.bar_label(),
            self.s.colorbar_slices,
            50,
            10,
            viridis,
        )
    }
}

// ---------------------------------------------------------------- marginal densities

/// Gaussian kernel density estimate of `x` at `at`, per unit of x.
fn kde(x: &[f64], h: f64, at: f64) -> f64 {
    let norm = 1.0 / (x.len() as f64 * h * (2.0 * std::f64::consts::PI).sqrt());
    norm * x
        .iter()
        .map(|&xi| (-0.5 * ((at - xi) / h).powi(2)).exp())
        .sum::<f64>()
}

/// Bandwidth by Silverman's rule of thumb, h = 0.9·min(σ, IQR/1.34)·n^(−1/5)
/// (Silverman 1986, eq. 3.31); σ alone when the IQR is zero. None without spread.
fn silverman_bandwidth(x: &[f64]) -> Option<f64> {
    if x.len() < 2 {
        return None;
    }
    let m = stats::moments(x);
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let pos = p * (sorted.len() - 1) as f64;
        let i = pos.floor() as usize;
        let f = pos - i as f64;
        let j = (i + 1).min(sorted.len() - 1);
        sorted[i] * (1.0 - f) + sorted[j] * f
    };
    let iqr = q(0.75) - q(0.25);
    let spread = if iqr > 0.0 {
        m.deviation.min(iqr / 1.34)
    } else {
        m.deviation
    };
    let h = 0.9 * spread * (x.len() as f64).powf(-0.2);
    (h > 0.0 && h.is_finite()).then_some(h)
}

struct MarginalPlot<'a> {
    d: &'a Marginals,
    bandwidths: Vec<Option<f64>>,
    s: &'a ReportSettings,
}

/// Marginal densities of μ (Fig. 10): one Gaussian-kernel density curve per grid point,
/// x in km, y per 1000 km. Points with fewer than two distinct samples are listed in the
/// legend but not drawn. One data polyline per drawn point.
pub fn plot_marginals(
    dir: &Path,
    stem: &str,
    d: &Marginals,
    s: &ReportSettings,
) -> Result<FigureFiles, ReportError> {
    const FIG: &str = "marginal densities";
    if d.points.is_empty() {
        return Err(invalid(FIG, "points", "is empty".to_owned()));
    }
    for (i, (_, x)) in d.points.iter().enumerate() {
        if let Some(j) = x.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                FIG,
                format!("points[{i}].1[{j}]"),
                format!("sample {} km is not finite", x[j]),
            ));
        }
    }
    let bandwidths: Vec<Option<f64>> = d
        .points
        .iter()
        .map(|(_, x)| silverman_bandwidth(x))
        .collect();
    if bandwidths.iter().all(Option::is_none) {
        return Err(invalid(
            FIG,
            "points",
            "no grid point has two or more distinct samples of μ".to_owned(),
        ));
    }
    render(dir, stem, s, &MarginalPlot { d, bandwidths, s })
}

impl Plot for MarginalPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let drawn = || {
            self.d
                .points
                .iter()
                .zip(&self.bandwidths)
                .filter_map(|((_, x), h)| h.map(|h| (x, h)))
        };
        let x0 = drawn().map(|(x, h)| x.iter().fold(f64::INFINITY, |a, &b| a.min(b)) - 3.0 * h);
        let x0 = x0.fold(f64::INFINITY, f64::min);
        let x1 = drawn().map(|(x, h)| x.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) + 3.0 * h);
        let x1 = x1.fold(f64::NEG_INFINITY, f64::max);
        let n = self.s.density_points.max(10);
        let curves: Vec<Option<Vec<(f64, f64)>>> = self
            .d
            .points
            .iter()
            .zip(&self.bandwidths)
            .map(|((_, x), h)| {
                h.map(|h| {
                    (0..n)
                        .map(|i| {
                            let at = x0 + (x1 - x0) * i as f64 / (n - 1) as f64;
                            (at, 1000.0 * kde(x, h, at))
                        })
                        .collect()
                })
            })
            .collect();
        let top = curves
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |a, p| a.max(p.1));
        let mut chart = ChartBuilder::on(root)
            .caption("Marginal densities of the mileage μ", font(TITLE_PT))
            .margin(14)
            .x_label_area_size(55)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, 0.0..top * 1.45)?;
        let dy = decimals_for(top);
        let fx = |v: &f64| format!("{v:.0}");
        let fy = move |v: &f64| fixed(*v, dy);
        chart
            .configure_mesh()
            .x_desc("mileage μ (km)")
            .y_desc("probability density (1/1000 km)")
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.1))
            .label_style(font(TICK_PT))
            .axis_desc_style(font(DESC_PT))
            .draw()?;
        for (i, (((sx, sy), x), curve)) in self.d.points.iter().zip(&curves).enumerate() {
            let c = CATEGORY[i % CATEGORY.len()];
            let label = format!("s = ({sx:.2}, {sy:.2}) MN/m, n = {}", x.len());
            match curve {
                Some(pts) => {
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                        .label(label)
                        .legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                }
                None => {
                    chart
                        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
                        .label(format!("{label}: no spread, not drawn"))
                        .legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 20, y)], c.mix(0.3).stroke_width(1))
                        });
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(font(TICK_PT))
            .draw()?;
        Ok(())
    }
}

// ---------------------------------------------------------------- governing dimension

/// Legend names of the permitted dimensions, in `mileage::Condition::ALL` order.
const CONDITION_LABELS: [&str; 4] = [
    "flange height Sh",
    "flange thickness Sd",
    "flange steepness qR",
    "tread hollow",
];

/// Index of the largest share (the first on ties), None when no run was exhausted.
fn dominant(shares: &[f64; 4]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (k, &v) in shares.iter().enumerate() {
        if v > 0.0 && best.is_none_or(|b| v > shares[b]) {
            best = Some(k);
        }
    }
    best
}

struct GoverningPlot<'a> {
    d: &'a GoverningMap,
    s: &'a ReportSettings,
}

/// Which permitted dimension governs μ over the grid: each cell coloured by the
/// condition that was exhausted first in most runs (paler when it governed fewer),
/// with the share printed on small grids and a key of the four conditions.
pub fn plot_governing_map(
    dir: &Path,
    stem: &str,
    d: &GoverningMap,
    s: &ReportSettings,
) -> Result<FigureFiles, ReportError> {
    const FIG: &str = "governing map";
    check_grid(FIG, &d.sx_mn_per_m, &d.sy_mn_per_m, &d.shares, "shares")?;
    for (iy, row) in d.shares.iter().enumerate() {
        for (ix, sh) in row.iter().enumerate() {
            if let Some(k) = sh
                .iter()
                .position(|v| !v.is_finite() || *v < 0.0 || *v > 1.0 + 1e-9)
            {
                return Err(invalid(
                    FIG,
                    format!("shares[{iy}][{ix}][{k}]"),
                    format!("share {} is not in [0, 1]", sh[k]),
                ));
            }
        }
    }
    render(dir, stem, s, &GoverningPlot { d, s })
}

impl Plot for GoverningPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self.d;
        root.fill(&WHITE)?;
        let (w, _) = root.dim_in_pixel();
        let key_w = SIDE_PANEL_PX + 60;
        let (main, key) = root.split_horizontally(w.saturating_sub(key_w));
        let none = PathOverlay::default();
        let (xr, yr, ex, ey) = map_ranges(&d.sx_mn_per_m, &d.sy_mn_per_m, &none);
        let mut chart = ChartBuilder::on(&main)
            .caption("Governing permitted dimension", font(TITLE_PT))
            .margin(14)
            .x_label_area_size(55)
            .y_label_area_size(75)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        configure_map_mesh(&mut chart, xr, yr)?;
        let cells = d.shares.iter().enumerate().flat_map(|(iy, row)| {
            let (ex, ey) = (&ex, &ey);
            row.iter().enumerate().map(move |(ix, sh)| {
                let c = match dominant(sh) {
                    Some(k) => CATEGORY[k].mix(0.35 + 0.65 * sh[k].clamp(0.0, 1.0)),
                    None => MISSING_COLOR.to_rgba(),
                };
                Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], c.filled())
            })
        });
        chart.draw_series(cells)?;
        // Cell borders keep neighbouring cells of one condition apart.
        let borders = d.shares.iter().enumerate().flat_map(|(iy, row)| {
            let (ex, ey) = (&ex, &ey);
            (0..row.len()).map(move |ix| {
                Rectangle::new(
                    [(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])],
                    WHITE.stroke_width(1),
                )
            })
        });
        chart.draw_series(borders)?;
        if d.sx_mn_per_m.len() * d.sy_mn_per_m.len() <= self.s.max_labelled_cells {
            let labels = d.shares.iter().enumerate().flat_map(|(iy, row)| {
                let (sx, sy) = (&d.sx_mn_per_m, &d.sy_mn_per_m);
                row.iter().enumerate().filter_map(move |(ix, sh)| {
                    dominant(sh).map(|k| {
                        let style = font(TICK_PT).pos(plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Center,
                        ));
                        Text::new(format!("{:.0} %", 100.0 * sh[k]), (sx[ix], sy[iy]), style)
                    })
                })
            });
            chart.draw_series(labels)?;
        }
        // The key, in pixels of its own panel.
        let any_missing = d.shares.iter().flatten().any(|sh| dominant(sh).is_none());
        let mut entries: Vec<(&str, RGBAColor)> = CONDITION_LABELS
            .iter()
            .zip(CATEGORY)
            .map(|(l, c)| (*l, c.to_rgba()))
            .collect();
        if any_missing {
            entries.push(("no exhausted run", MISSING_COLOR.to_rgba()));
        }
        key.draw(&Text::new("governed by", (8, 70), font(DESC_PT)))?;
        for (i, (label, c)) in entries.iter().enumerate() {
            let y = 105 + 32 * i as i32;
            key.draw(&Rectangle::new([(8, y - 9), (28, y + 9)], c.filled()))?;
            key.draw(&Text::new(
                label.to_string(),
                (36, y),
                font(TICK_PT).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
            ))?;
        }
        let y = 105 + 32 * entries.len() as i32 + 10;
        key.draw(&Text::new("paler: governed", (8, y), font(TICK_PT - 1.0)))?;
        key.draw(&Text::new(
            "fewer of the runs",
            (8, y + 18),
            font(TICK_PT - 1.0),
        ))?;
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::profile::Profile;
    use crate::report::testkit::{
        Element, count, data_polylines, parse_xml, png_dimensions, scratch,
    };

    /// Parses both files of a figure: the SVG as XML, the PNG header against the settings.
    fn open(files: &FigureFiles, s: &ReportSettings) -> Vec<Element> {
        let png = std::fs::read(&files.png).expect("png written");
        assert_eq!(png_dimensions(&png), Ok((s.width_px, s.height_px)));
        let svg = std::fs::read_to_string(&files.svg).expect("svg written");
        let elements = parse_xml(&svg).unwrap_or_else(|e| panic!("{}: {e}", files.svg.display()));
        assert_eq!(elements[0].name, "svg");
        assert_eq!(
            elements[0].attr("width"),
            Some(s.width_px.to_string().as_str())
        );
        elements
    }

    /// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG, Knuth's MMIX).
    fn noise(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    pub(crate) fn sample_trace() -> OperationTrace {
        let mut runs = Vec::new();
        let mut km = 0.0;
        let mut state = 3u64;
        for i in 0..14 {
            let len = 60.0 + 50.0 * (noise(&mut state) + 1.0);
            runs.push(((i * 5 % 6) as u32 + 1, km, km + len));
            km += len;
        }
        OperationTrace {
            states: (1..=6).collect(),
            runs,
        }
    }

    /// S1002 with a tread hollow centred at y = 0 and flange-root wear near y = −28 mm,
    /// both growing in proportion to distance: 17 steps of 1500 km.
    pub(crate) fn sample_sequence() -> ProfileSequence {
        let p = Profile::s1002();
        let y = p.y_mm();
        let z0 = p.z_mm().to_vec();
        let steps = (0..17)
            .map(|k| {
                let km = 1500.0 * k as f64;
                let z = y
                    .iter()
                    .zip(&z0)
                    .map(|(&y, &z)| {
                        let tread = 0.06e-3 * km * (-(y / 18.0).powi(2)).exp();
                        let flange = 0.04e-3 * km * (-((y + 28.0) / 4.0).powi(2)).exp();
                        z - tread - flange
                    })
                    .collect();
                (km, z)
            })
            .collect();
        ProfileSequence {
            y_mm: y,
            steps,
            wheel: "wheelset 1, left".to_owned(),
        }
    }

    pub(crate) fn sample_band(n: usize) -> ProfileBand {
        let seq = sample_sequence();
        let (_, worn) = &seq.steps[seq.steps.len() - 1];
        let mut state = 11u64;
        let realizations = (0..n)
            .map(|_| {
                let a = 1.0 + 0.3 * noise(&mut state);
                let c = 6.0 * noise(&mut state);
                seq.y_mm
                    .iter()
                    .zip(worn)
                    .map(|(&y, &z)| z + (a - 1.0) * 1.2 * (-((y - c) / 18.0).powi(2)).exp())
                    .collect()
            })
            .collect();
        ProfileBand {
            y_mm: seq.y_mm,
            realizations,
            distance_km: 24_000.0,
        }
    }

    /// M(s) = 200 000 km − 9000·(s_x − 4)² − 30 000·(s_y − 1.5)²: interior maximum at (4, 1.5).
    pub(crate) fn sample_field(nan_at: Option<(usize, usize)>) -> FieldGrid {
        let sx: Vec<f64> = vec![1.0, 2.5, 4.0, 5.5, 7.0];
        let sy: Vec<f64> = vec![0.5, 1.0, 1.5, 2.0];
        let values = sy
            .iter()
            .enumerate()
            .map(|(iy, &y)| {
                sx.iter()
                    .enumerate()
                    .map(|(ix, &x)| {
                        if nan_at == Some((iy, ix)) {
                            f64::NAN
                        } else {
                            200_000.0 - 9000.0 * (x - 4.0).powi(2) - 30_000.0 * (y - 1.5).powi(2)
                        }
                    })
                    .collect()
            })
            .collect();
        FieldGrid {
            sx_mn_per_m: sx,
            sy_mn_per_m: sy,
            values,
        }
    }

    pub(crate) fn sample_overlay() -> PathOverlay {
        PathOverlay {
            path: vec![(1.5, 0.7), (2.6, 1.1), (3.5, 1.4), (3.95, 1.5)],
            optimum: Some((3.95, 1.5)),
        }
    }

    pub(crate) fn sample_marginals() -> Marginals {
        let mut state = 5u64;
        let points = [(2.5, 1.0), (4.0, 1.5), (5.5, 2.0)]
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let m = 160_000.0 + 20_000.0 * i as f64;
                (
                    p,
                    (0..40).map(|_| m + 30_000.0 * noise(&mut state)).collect(),
                )
            })
            .chain(std::iter::once(((7.0, 2.0), vec![150_000.0])))
            .collect();
        Marginals { points }
    }

    pub(crate) fn sample_governing() -> GoverningMap {
        let sx = vec![1.0, 2.5, 4.0, 5.5];
        let sy = vec![0.5, 1.0, 1.5];
        let shares = sy
            .iter()
            .enumerate()
            .map(|(iy, _)| {
                sx.iter()
                    .enumerate()
                    .map(|(ix, _)| match (ix + iy) % 4 {
                        0 => [0.7, 0.3, 0.0, 0.0],
                        1 => [0.1, 0.8, 0.1, 0.0],
                        2 => [0.0, 0.0, 0.0, 1.0],
                        _ if iy == 2 => [0.0; 4],
                        _ => [0.0, 0.0, 0.55, 0.45],
                    })
                    .collect()
            })
            .collect();
        GoverningMap {
            sx_mn_per_m: sx,
            sy_mn_per_m: sy,
            shares,
        }
    }

    #[test]
    fn operation_trace_is_one_step_polyline_through_every_run() {
        let (_dir, dir) = scratch("fig7");
        let s = ReportSettings::default();
        let trace = sample_trace();
        let files = plot_operation_trace(&dir, "fig7", &trace, &s).expect("renders");
        let el = open(&files, &s);
        assert_eq!(data_polylines(&el), 1);
        let line = el
            .iter()
            .find(|e| {
                e.name == "polyline"
                    && e.attr("points")
                        .is_some_and(|p| p.split_whitespace().count() > 2)
            })
            .expect("step polyline");
        // Two vertices per run: the run's start and end at its state's level.
        assert_eq!(
            line.attr("points").map(|p| p.split_whitespace().count()),
            Some(2 * trace.runs.len())
        );
    }

    #[test]
    fn operation_trace_with_a_backwards_run_names_the_run() {
        let (_dir, dir) = scratch("fig7-bad");
        let mut trace = sample_trace();
        trace.runs[3].2 = trace.runs[3].1 - 1.0;
        let err = plot_operation_trace(&dir, "fig7", &trace, &ReportSettings::default())
            .expect_err("end before start");
        assert!(err.to_string().contains("runs[3]"), "{err}");
    }

    #[test]
    fn selected_steps_keep_first_and_last_and_at_most_max() {
        assert_eq!(selected_steps(5, 11), vec![0, 1, 2, 3, 4]);
        assert_eq!(selected_steps(17, 11), vec![0, 2, 4, 6, 8, 10, 12, 14, 16]);
        assert_eq!(selected_steps(12, 11), vec![0, 2, 4, 6, 8, 10, 11]);
        for n in 1..200 {
            let v = selected_steps(n, 11);
            assert!(v.len() <= 11, "n = {n}: {v:?}");
            assert_eq!(v[0], 0);
            assert_eq!(*v.last().unwrap(), n - 1);
            assert!(v.windows(2).all(|w| w[1] > w[0]));
        }
    }

    #[test]
    fn profile_sequence_draws_every_kth_profile_and_its_decrement() {
        let (_dir, dir) = scratch("fig8");
        let s = ReportSettings::default();
        let seq = sample_sequence();
        let files = plot_profile_sequence(&dir, "fig8", &seq, &s).expect("renders");
        let el = open(&files, &s);
        let m = selected_steps(seq.steps.len(), s.max_profiles).len();
        assert_eq!(m, 9);
        // m profiles above, m − 1 decrements (all but the reference) below.
        assert_eq!(data_polylines(&el), 2 * m - 1);
        // The colour bar: one rect per slice at least.
        assert!(count(&el, "rect") >= s.colorbar_slices);
    }

    #[test]
    fn profile_sequence_with_a_short_profile_names_the_step() {
        let (_dir, dir) = scratch("fig8-bad");
        let mut seq = sample_sequence();
        seq.steps[4].1.pop();
        let err = plot_profile_sequence(&dir, "fig8", &seq, &ReportSettings::default())
            .expect_err("length mismatch");
        assert!(
            matches!(err, ReportError::InvalidData { ref field, .. } if field == "steps[4].1"),
            "{err}"
        );
    }

    #[test]
    fn profile_band_draws_each_realization_mean_and_sigma_band() {
        let (_dir, dir) = scratch("fig9");
        let s = ReportSettings::default();
        let band = sample_band(7);
        let files = plot_profile_band(&dir, "fig9", &band, &s).expect("renders");
        let el = open(&files, &s);
        // 7 realizations and the mean above, 7 deviations below.
        assert_eq!(data_polylines(&el), 2 * 7 + 1);
        assert_eq!(count(&el, "polygon"), 2);
    }

    #[test]
    fn field_map_draws_one_cell_per_grid_point_path_and_optimum() {
        let (_dir, dir) = scratch("fig10");
        let s = ReportSettings::default();
        let field = sample_field(Some((0, 4)));
        let files = plot_field_map(
            &dir,
            "mean",
            &field,
            FieldQuantity::Mean,
            &sample_overlay(),
            &s,
        )
        .expect("renders");
        let el = open(&files, &s);
        assert_eq!(data_polylines(&el), 1, "the path is the only data polyline");
        // Star = outline + fill on the map, one more in the key.
        assert_eq!(count(&el, "polygon"), 3);
        assert!(count(&el, "rect") >= 20 + s.colorbar_slices);
        // The missing cell is grey: in the map and in the legend.
        let grey = el
            .iter()
            .filter(|e| e.name == "rect" && e.attr("fill") == Some("#DDDDDD"))
            .count();
        assert_eq!(grey, 2);
        // 19 finite cells are labelled with their value (5 × 4 ≤ max_labelled_cells).
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        assert_eq!(
            svg.matches("\n200000\n").count(),
            2,
            "the maximum: its cell label and the colour bar top"
        );
        let deviation = plot_field_map(
            &dir,
            "dev",
            &field,
            FieldQuantity::Deviation,
            &PathOverlay::default(),
            &s,
        )
        .expect("renders without overlay");
        assert_eq!(data_polylines(&open(&deviation, &s)), 0);
    }

    #[test]
    fn field_map_rejects_ragged_rows_and_infinite_values() {
        let (_dir, dir) = scratch("fig10-bad");
        let s = ReportSettings::default();
        let ov = PathOverlay::default();
        let mut field = sample_field(None);
        field.values[2].pop();
        let err =
            plot_field_map(&dir, "m", &field, FieldQuantity::Mean, &ov, &s).expect_err("ragged");
        assert!(err.to_string().contains("values[2]"), "{err}");
        let mut field = sample_field(None);
        field.values[1][3] = f64::INFINITY;
        let err = plot_field_map(&dir, "m", &field, FieldQuantity::Mean, &ov, &s).expect_err("inf");
        assert!(err.to_string().contains("values[1][3]"), "{err}");
    }

    #[test]
    fn contour_of_a_linear_field_is_the_straight_isoline() {
        // v = x + 2y on a 3 × 3 grid: the isoline v = 2.5 is the line x = 2.5 − 2y.
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 1.0, 2.0];
        let v: Vec<Vec<f64>> = y
            .iter()
            .map(|&b| x.iter().map(|&a| a + 2.0 * b).collect())
            .collect();
        let segs = contour_segments(&x, &y, &v, 2.5);
        assert!(!segs.is_empty());
        for s in &segs {
            for p in s {
                assert!(
                    (p.0 + 2.0 * p.1 - 2.5).abs() < 1e-12,
                    "{p:?} off the isoline"
                );
            }
        }
        // A level outside the range crosses nothing; a missing point drops its blocks.
        assert!(contour_segments(&x, &y, &v, 10.0).is_empty());
        let mut holed = v.clone();
        holed[1][1] = f64::NAN;
        assert!(contour_segments(&x, &y, &holed, 2.5).is_empty());
    }

    #[test]
    fn contour_saddle_is_split_by_the_block_mean() {
        // Corners 1, 0, 1, 0 (counter-clockwise): level 0.5 crosses all four edges.
        let v = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let segs = contour_segments(&[0.0, 1.0], &[0.0, 1.0], &v, 0.4);
        // Mean 0.5 ≥ 0.4: the high corners (0,0) and (1,1) connect, the lows are cut off.
        assert_eq!(segs.len(), 2);
        let near = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).abs() + (p.1 - q.1).abs() < 1e-12;
        assert!(
            segs.iter()
                .any(|s| near(s[0], (0.6, 0.0)) && near(s[1], (1.0, 0.4)))
        );
        assert!(
            segs.iter()
                .any(|s| near(s[0], (0.4, 1.0)) && near(s[1], (0.0, 0.6)))
        );
    }

    #[test]
    fn cell_edges_lie_midway_between_grid_points() {
        assert_eq!(cell_edges(&[1.0, 2.0, 4.0]), vec![0.5, 1.5, 3.0, 5.0]);
        assert_eq!(cell_edges(&[10.0]), vec![9.5, 10.5]);
    }

    #[test]
    fn cell_edges_of_a_coarse_stiffness_grid_stay_non_negative() {
        // The README job's 2×2 grid, s_x 5 and 60 MN/m: the outer cell would start at
        // −22.5 MN/m; it starts at 0.
        assert_eq!(cell_edges(&[5.0, 60.0]), vec![0.0, 32.5, 87.5]);
        assert_eq!(cell_edges(&[0.2]), vec![0.0, 0.7]);
    }

    #[test]
    fn kernel_density_integrates_to_one() {
        let x = [150_000.0, 162_000.0, 171_000.0, 190_000.0, 205_000.0];
        let h = silverman_bandwidth(&x).expect("spread");
        let (a, b, n) = (x[0] - 8.0 * h, x[4] + 8.0 * h, 4000);
        let dx = (b - a) / n as f64;
        let integral: f64 = (0..=n)
            .map(|i| {
                let w = if i == 0 || i == n { 0.5 } else { 1.0 };
                w * kde(&x, h, a + i as f64 * dx)
            })
            .sum::<f64>()
            * dx;
        // Trapezoid error on a Gaussian sum this finely sampled is far below 1e-6;
        // the tails beyond 8h hold < 1e-15.
        assert!((integral - 1.0).abs() < 1e-6, "{integral}");
    }

    #[test]
    fn silverman_bandwidth_matches_hand_computation() {
        // 1..=8: s = sqrt(6), IQR (linear interpolation) = 6.25 − 2.75 = 3.5, 3.5/1.34 = 2.612;
        // min = 2.449; h = 0.9 · 2.449 · 8^(−0.2) = 1.4483.
        let x: Vec<f64> = (1..=8).map(f64::from).collect();
        let h = silverman_bandwidth(&x).expect("spread");
        let expect = 0.9 * 6f64.sqrt() * 8f64.powf(-0.2);
        assert!((h - expect).abs() < 1e-12, "{h} vs {expect}");
        assert_eq!(silverman_bandwidth(&[3.0, 3.0, 3.0]), None);
        assert_eq!(silverman_bandwidth(&[3.0]), None);
    }

    #[test]
    fn marginals_draw_one_density_per_point_with_spread() {
        let (_dir, dir) = scratch("marg");
        let s = ReportSettings::default();
        let files = plot_marginals(&dir, "marg", &sample_marginals(), &s).expect("renders");
        let el = open(&files, &s);
        // Three points with 40 samples each; the single-sample point is only in the legend.
        assert_eq!(data_polylines(&el), 3);
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        assert!(svg.contains("no spread, not drawn"));
    }

    #[test]
    fn governing_map_colours_each_cell_by_its_dominant_condition() {
        let (_dir, dir) = scratch("gov");
        let s = ReportSettings::default();
        let map = sample_governing();
        let files = plot_governing_map(&dir, "gov", &map, &s).expect("renders");
        let el = open(&files, &s);
        let filled = |hex: &str| {
            el.iter()
                .filter(|e| e.name == "rect" && e.attr("fill") == Some(hex))
                .count()
        };
        let mut expect = [0usize; 4];
        let mut empty = 0;
        for sh in map.shares.iter().flatten() {
            match dominant(sh) {
                Some(k) => expect[k] += 1,
                None => empty += 1,
            }
        }
        assert_eq!(expect, [3, 3, 2, 3]);
        assert_eq!(empty, 1);
        // Each condition: its cells plus its key square.
        for (k, c) in CATEGORY.iter().take(4).enumerate() {
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert_eq!(filled(&hex), expect[k] + 1, "condition {k} ({hex})");
        }
        assert_eq!(filled("#DDDDDD"), empty + 1);
    }

    #[test]
    fn dominant_condition_prefers_the_first_on_ties_and_none_without_runs() {
        assert_eq!(dominant(&[0.5, 0.5, 0.0, 0.0]), Some(0));
        assert_eq!(dominant(&[0.0, 0.2, 0.0, 0.8]), Some(3));
        assert_eq!(dominant(&[0.0; 4]), None);
    }
}
