//! The report: figures like the paper's Figs. 7–10 and an `index.html` that shows them.
//!
//! Every figure function takes a plain data struct that the sweep outputs, the operation
//! process and the mileage loop map onto directly, and writes the figure twice, as SVG
//! (`plotters::SVGBackend`) and PNG (`plotters::BitMapBackend`), with the same drawing
//! code. `write_report` renders every input that is present and writes `index.html`;
//! an input that is missing (or whose data cannot be drawn) is listed in the HTML as
//! "not available" with the reason, so `wheelwear report DIR` is one call.
//!
//! Figures and their data:
//! - Fig. 7, [`OperationTrace`]: state of the semi-Markov process vs distance covered.
//! - Fig. 8, [`ProfileSequence`]: every k-th worn profile of one realization, and the
//!   radius decrement against the first profile so that the worn regions are legible.
//! - Fig. 9, [`ProfileBand`]: profile realizations at one distance, their mean and the
//!   mean ± σ band.
//! - Fig. 10, [`FieldGrid`] with a [`PathOverlay`]: maps of Eμ and Dμ over (s_x, s_y) with
//!   the optimisation path and the optimum; [`Marginals`]: densities of μ at grid points.
//! - [`GoverningMap`]: which permitted dimension governs μ over the grid.

mod figures;
mod html;
pub mod sweep;

#[cfg(test)]
mod testkit;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use figures::{
    FieldQuantity, check_font, plot_field_map, plot_governing_map, plot_marginals,
    plot_operation_trace, plot_profile_band, plot_profile_sequence, selected_steps,
};
pub use html::{escape_html, write_index_html};

/// Errors of the report. Messages name the file or the data field and the value.
#[derive(Debug, Error)]
pub enum ReportError {
    /// plotters could not load a sans-serif font; every figure needs one for its labels.
    #[error(
        "no usable sans-serif font for the figures ({message}); install DejaVu fonts \
         (e.g. the `fonts-dejavu-core` package) under /usr/share/fonts"
    )]
    Font { message: String },
    /// Writing a file or creating the report directory failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The plotting backend failed while drawing a figure.
    #[error("cannot draw {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    /// The data handed to a figure cannot be drawn (empty, mismatched lengths, NaN, ...).
    #[error("{figure}: field `{field}`: {message}")]
    InvalidData {
        figure: &'static str,
        field: String,
        message: String,
    },
}

/// Numerical and layout knobs of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReportSettings {
    /// Figure width in pixels (PNG) or user units (SVG). Default 900; below ~600 the
    /// axis labels start to overlap.
    pub width_px: u32,
    /// Figure height in pixels. Default 600.
    pub height_px: u32,
    /// Fig. 8 draws every k-th profile with k chosen so that at most this many curves
    /// appear (first and last always included). Default 11; more curves blur into one.
    pub max_profiles: usize,
    /// Points at which each marginal density is evaluated. Default 200.
    pub density_points: usize,
    /// Colour-bar resolution (slices). Default 64; fewer makes visible steps.
    pub colorbar_slices: usize,
    /// Maps print the value in every cell when the grid has at most this many cells.
    /// Default 64; above that the labels crowd each other.
    pub max_labelled_cells: usize,
}

impl Default for ReportSettings {
    fn default() -> Self {
        Self {
            width_px: 900,
            height_px: 600,
            max_profiles: 11,
            density_points: 200,
            colorbar_slices: 64,
            max_labelled_cells: 64,
        }
    }
}

/// A realization of the operation process (Fig. 7).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OperationTrace {
    /// State numbers of the process (directed runs on lines); the y axis spans them all,
    /// including states this realization never visited.
    pub states: Vec<u32>,
    /// Runs in order: (state number, start km, end km), distance covered by the vehicle.
    pub runs: Vec<(u32, f64, f64)>,
}

/// Worn profiles of one wheel in one realization, one per wear step (Fig. 8).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ProfileSequence {
    /// Lateral coordinate of the profile grid, mm (flange side negative).
    pub y_mm: Vec<f64>,
    /// (distance covered km, wheel profile height z mm or rolling radius mm at each y),
    /// in order of distance; the first one is the reference for the radius decrement.
    pub steps: Vec<(f64, Vec<f64>)>,
    /// Which wheel this is (e.g. "wheelset 1, left"); shown in the title.
    pub wheel: String,
}

/// Profile realizations of one wheel at one distance (Fig. 9).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ProfileBand {
    /// Lateral coordinate, mm.
    pub y_mm: Vec<f64>,
    /// One profile (height z mm or radius mm at each y) per realization.
    pub realizations: Vec<Vec<f64>>,
    /// Distance covered at which the realizations were taken, km.
    pub distance_km: f64,
}

/// A scalar field over the stiffness grid (Fig. 10).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FieldGrid {
    /// Longitudinal guidance stiffness of each grid column, MN/m, ascending.
    pub sx_mn_per_m: Vec<f64>,
    /// Lateral guidance stiffness of each grid row, MN/m, ascending.
    pub sy_mn_per_m: Vec<f64>,
    /// values[iy][ix], km; NaN marks a grid point without data.
    pub values: Vec<Vec<f64>>,
}

/// The optimisation drawn over the maps of Fig. 10.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PathOverlay {
    /// Points visited by the gradient method, (s_x, s_y) in MN/m, in order.
    pub path: Vec<(f64, f64)>,
    /// The optimum s*, (s_x, s_y) in MN/m.
    pub optimum: Option<(f64, f64)>,
}

/// Mileage samples at a few grid points, for the marginal densities of μ.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Marginals {
    /// ((s_x, s_y) MN/m, samples of μ km).
    pub points: Vec<((f64, f64), Vec<f64>)>,
}

/// Per grid point, the share of runs each permitted dimension governed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GoverningMap {
    /// s_x of each grid column, MN/m, ascending.
    pub sx_mn_per_m: Vec<f64>,
    /// s_y of each grid row, MN/m, ascending.
    pub sy_mn_per_m: Vec<f64>,
    /// shares[iy][ix] in the order of `mileage::Condition::ALL` (flange height, flange
    /// thickness, qR, hollow); all zero marks a grid point without exhausted runs.
    pub shares: Vec<Vec<[f64; 4]>>,
}

/// The optimum and its statistics, for the key numbers of `index.html`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OptimumSummary {
    pub s_x_mn_per_m: f64,
    pub s_y_mn_per_m: f64,
    /// M(s*) = Eμ(s*), km.
    pub mean_km: f64,
    /// Standard error of M(s*), km.
    pub standard_error_km: f64,
    /// D(s*) = Dμ(s*), km.
    pub deviation_km: f64,
}

/// Sample counts of the sweep.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SampleCounts {
    pub grid_points: usize,
    pub seeds: usize,
    /// Successful realizations.
    pub samples: usize,
    /// Realizations that failed.
    pub failed: usize,
}

/// Text content of `index.html`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReportSummary {
    pub scenario_name: String,
    pub scenario_hash: String,
    pub optimum: Option<OptimumSummary>,
    pub counts: Option<SampleCounts>,
    /// (parameter, value) rows of the scenario summary table.
    pub scenario_table: Vec<(String, String)>,
    /// Free-form remarks shown under the key numbers (warnings, stop reason, ...).
    pub notes: Vec<String>,
}

/// One report input: present, or missing with the reason shown in the HTML.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Input<T> {
    Present(T),
    Missing(String),
}

impl<T> Default for Input<T> {
    fn default() -> Self {
        Self::Missing("not provided".to_owned())
    }
}

impl<T> From<T> for Input<T> {
    fn from(value: T) -> Self {
        Self::Present(value)
    }
}

impl<T> Input<T> {
    fn get(&self) -> Result<&T, &str> {
        match self {
            Self::Present(v) => Ok(v),
            Self::Missing(reason) => Err(reason),
        }
    }
}

/// Everything `write_report` can draw; each input may be missing.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReportInputs {
    pub summary: ReportSummary,
    pub operation: Input<OperationTrace>,
    pub profiles: Input<ProfileSequence>,
    pub band: Input<ProfileBand>,
    pub mean_field: Input<FieldGrid>,
    pub deviation_field: Input<FieldGrid>,
    /// Drawn over both maps; empty draws nothing.
    pub overlay: PathOverlay,
    pub marginals: Input<Marginals>,
    pub governing: Input<GoverningMap>,
    pub settings: ReportSettings,
}

/// The two files of one rendered figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureFiles {
    pub svg: PathBuf,
    pub png: PathBuf,
}

/// What happened to one figure of the report.
#[derive(Clone, Debug, PartialEq)]
pub enum FigureOutcome {
    Rendered(FigureFiles),
    NotAvailable(String),
}

/// One figure slot of the report, in the order of `index.html`.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureStatus {
    /// File stem, e.g. `fig7_operation`.
    pub stem: String,
    pub title: String,
    /// What the figure shows, one or two sentences.
    pub caption: String,
    pub outcome: FigureOutcome,
}

/// The files `write_report` wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportFiles {
    pub index_html: PathBuf,
    pub figures: Vec<FigureStatus>,
}

/// The Eμ and Dμ maps and the governing map from the sweep's per-point fields (stiffness
/// in N/m there, MN/m here); a grid point without a value becomes NaN / all-zero shares.
pub fn grids_from_fields(
    points: &[crate::sweep::output::PointFields],
) -> (FieldGrid, FieldGrid, GoverningMap) {
    let axis = |f: fn(&crate::sweep::output::PointFields) -> f64| {
        let mut v: Vec<f64> = points.iter().map(|p| f(p) * 1e-6).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let sx = axis(|p| p.s_x_n_per_m);
    let sy = axis(|p| p.s_y_n_per_m);
    let mut mean = vec![vec![f64::NAN; sx.len()]; sy.len()];
    let mut dev = mean.clone();
    let mut shares = vec![vec![[0.0; 4]; sx.len()]; sy.len()];
    for p in points {
        let find = |axis: &[f64], v: f64| axis.iter().position(|a| *a == v * 1e-6);
        if let (Some(ix), Some(iy)) = (find(&sx, p.s_x_n_per_m), find(&sy, p.s_y_n_per_m)) {
            mean[iy][ix] = p.mean_mu_km.unwrap_or(f64::NAN);
            dev[iy][ix] = p.deviation_mu_km.unwrap_or(f64::NAN);
            shares[iy][ix] = p.governing_share;
        }
    }
    let grid = |values| FieldGrid {
        sx_mn_per_m: sx.clone(),
        sy_mn_per_m: sy.clone(),
        values,
    };
    let governing = GoverningMap {
        sx_mn_per_m: sx.clone(),
        sy_mn_per_m: sy.clone(),
        shares,
    };
    (grid(mean), grid(dev), governing)
}

/// Renders every figure whose input is present into `dir` and writes `dir/index.html`.
///
/// Missing inputs and inputs whose data cannot be drawn become "not available" entries;
/// a missing font or a failing write is an error (nothing else would render either).
pub fn write_report(dir: &Path, inputs: &ReportInputs) -> Result<ReportFiles, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    check_font()?;
    let s = &inputs.settings;
    let ov = &inputs.overlay;
    let mut figures = Vec::new();
    let mut add = |stem: &str,
                   title: &str,
                   caption: &str,
                   result: Result<Result<FigureFiles, ReportError>, &str>|
     -> Result<(), ReportError> {
        let outcome = match result {
            Ok(Ok(files)) => FigureOutcome::Rendered(files),
            Ok(Err(e @ ReportError::InvalidData { .. })) => {
                FigureOutcome::NotAvailable(e.to_string())
            }
            Ok(Err(e)) => return Err(e),
            Err(reason) => FigureOutcome::NotAvailable(reason.to_owned()),
        };
        if let FigureOutcome::NotAvailable(_) = outcome {
            // A figure of an earlier report of this directory would contradict index.html.
            for ext in ["svg", "png"] {
                let _ = std::fs::remove_file(dir.join(format!("{stem}.{ext}")));
            }
        }
        figures.push(FigureStatus {
            stem: stem.to_owned(),
            title: title.to_owned(),
            caption: caption.to_owned(),
            outcome,
        });
        Ok(())
    };
    let stem = "fig7_operation";
    add(
        stem,
        "Operation realization (Fig. 7)",
        "State of the semi-Markov operation process (directed run on a line) against the \
         distance covered, for one seed.",
        inputs
            .operation
            .get()
            .map(|d| plot_operation_trace(dir, stem, d, s)),
    )?;
    let stem = "fig8_profiles";
    add(
        stem,
        "Sequence of worn profiles (Fig. 8)",
        "Every k-th wheel profile of one realization at the reference stiffness, coloured \
         by distance; below, the radius decrement against the first profile.",
        inputs
            .profiles
            .get()
            .map(|d| plot_profile_sequence(dir, stem, d, s)),
    )?;
    let stem = "fig9_band";
    add(
        stem,
        "Profile realizations (Fig. 9)",
        "Wheel profile realizations (grey), their mean (bold) and the mean ± σ band; \
         below, each realization's deviation from the mean.",
        inputs
            .band
            .get()
            .map(|d| plot_profile_band(dir, stem, d, s)),
    )?;
    let stem = "fig10_mean";
    add(
        stem,
        "Expected mileage M(s) = Eμ(s) (Fig. 10)",
        "Expected mileage between re-profilings over the guidance stiffnesses, with the \
         optimisation path and the optimum s* (star).",
        inputs
            .mean_field
            .get()
            .map(|d| plot_field_map(dir, stem, d, FieldQuantity::Mean, ov, s)),
    )?;
    let stem = "fig10_deviation";
    add(
        stem,
        "Mileage deviation D(s) = Dμ(s) (Fig. 10)",
        "Standard deviation of the mileage over the guidance stiffnesses, with the \
         optimisation path and the optimum s* (star).",
        inputs
            .deviation_field
            .get()
            .map(|d| plot_field_map(dir, stem, d, FieldQuantity::Deviation, ov, s)),
    )?;
    let stem = "fig10_marginals";
    add(
        stem,
        "Marginal densities of μ (Fig. 10)",
        "Kernel density estimates of the mileage μ at selected grid points.",
        inputs
            .marginals
            .get()
            .map(|d| plot_marginals(dir, stem, d, s)),
    )?;
    let stem = "governing";
    add(
        stem,
        "Governing permitted dimension",
        "Over the grid, the permitted dimension that was exhausted first in most runs, \
         with its share of the runs.",
        inputs
            .governing
            .get()
            .map(|d| plot_governing_map(dir, stem, d, s)),
    )?;
    let index_html = write_index_html(dir, &inputs.summary, &figures)?;
    Ok(ReportFiles {
        index_html,
        figures,
    })
}

#[cfg(test)]
mod tests {
    use super::figures::tests as sample;
    use super::testkit::{data_polylines, parse_xml, png_dimensions, scratch};
    use super::*;

    fn full_inputs() -> ReportInputs {
        ReportInputs {
            summary: ReportSummary {
                scenario_name: "paper <tiny> & fast".to_owned(),
                scenario_hash: "0123abcd".to_owned(),
                optimum: Some(OptimumSummary {
                    s_x_mn_per_m: 3.95,
                    s_y_mn_per_m: 1.5,
                    mean_km: 199_980.0,
                    standard_error_km: 2_400.0,
                    deviation_km: 31_000.0,
                }),
                counts: Some(SampleCounts {
                    grid_points: 20,
                    seeds: 8,
                    samples: 158,
                    failed: 2,
                }),
                scenario_table: vec![
                    ("vehicle".to_owned(), "Manchester benchmark 1".to_owned()),
                    ("wheel / rail".to_owned(), "S1002 / UIC60".to_owned()),
                ],
                notes: vec!["stopped: step below tolerance".to_owned()],
            },
            operation: sample::sample_trace().into(),
            profiles: sample::sample_sequence().into(),
            band: sample::sample_band(6).into(),
            mean_field: sample::sample_field(None).into(),
            deviation_field: Input::Missing("fields.json has no Dμ column".to_owned()),
            overlay: sample::sample_overlay(),
            marginals: sample::sample_marginals().into(),
            governing: sample::sample_governing().into(),
            settings: ReportSettings::default(),
        }
    }

    #[test]
    fn report_renders_every_present_figure_and_lists_missing_ones() {
        let (_dir, dir) = scratch("full");
        let inputs = full_inputs();
        let files = write_report(&dir, &inputs).expect("report");
        assert_eq!(files.figures.len(), 7);
        let html = std::fs::read_to_string(&files.index_html).expect("index.html");
        parse_xml(&html).expect("index.html well-formed");
        let mut rendered = 0;
        for f in &files.figures {
            match &f.outcome {
                FigureOutcome::Rendered(ff) => {
                    rendered += 1;
                    let png = std::fs::read(&ff.png).expect("png");
                    assert_eq!(png_dimensions(&png), Ok((900, 600)), "{}", f.stem);
                    let svg = std::fs::read_to_string(&ff.svg).expect("svg");
                    parse_xml(&svg).unwrap_or_else(|e| panic!("{}: {e}", f.stem));
                    assert!(
                        html.contains(&format!("src=\"{}.png\"", f.stem)),
                        "{}",
                        f.stem
                    );
                    assert!(
                        html.contains(&format!("href=\"{}.svg\"", f.stem)),
                        "{}",
                        f.stem
                    );
                }
                FigureOutcome::NotAvailable(reason) => {
                    assert_eq!(f.stem, "fig10_deviation");
                    assert_eq!(reason, "fields.json has no Dμ column");
                }
            }
        }
        assert_eq!(rendered, 6);
        assert!(html.contains("not available: fields.json has no Dμ column"));
        assert!(html.contains("paper &lt;tiny&gt; &amp; fast"));
        // The profile band of 6 realizations: 2·6 + 1 data curves.
        let band = std::fs::read_to_string(dir.join("fig9_band.svg")).expect("band svg");
        assert_eq!(data_polylines(&parse_xml(&band).expect("xml")), 13);
    }

    #[test]
    fn a_figure_no_longer_available_leaves_no_stale_file_behind() {
        let (_dir, dir) = scratch("stale");
        let mut inputs = full_inputs();
        inputs.deviation_field = sample::sample_field(None).into();
        write_report(&dir, &inputs).expect("first report");
        assert!(dir.join("fig10_deviation.png").exists());
        inputs.deviation_field = Input::Missing("gone".to_owned());
        write_report(&dir, &inputs).expect("second report");
        assert!(!dir.join("fig10_deviation.png").exists());
        assert!(!dir.join("fig10_deviation.svg").exists());
        assert!(dir.join("fig10_mean.png").exists());
    }

    #[test]
    fn report_lists_undrawable_data_as_not_available_instead_of_failing() {
        let (_dir, dir) = scratch("bad-data");
        let mut inputs = ReportInputs::default();
        let mut band = sample::sample_band(3);
        band.realizations[1][5] = f64::NAN;
        inputs.band = band.into();
        let files = write_report(&dir, &inputs).expect("report");
        let band = files
            .figures
            .iter()
            .find(|f| f.stem == "fig9_band")
            .expect("slot");
        match &band.outcome {
            FigureOutcome::NotAvailable(reason) => {
                assert!(reason.contains("realizations[1][5]"), "{reason}")
            }
            other => panic!("expected not available, got {other:?}"),
        }
        assert!(
            files
                .figures
                .iter()
                .filter(|f| f.stem != "fig9_band")
                .all(|f| f.outcome == FigureOutcome::NotAvailable("not provided".to_owned()))
        );
        assert!(!dir.join("fig9_band.png").exists());
    }

    #[test]
    fn report_inputs_read_from_json_with_every_part_optional() {
        // What an integrator's parser produces: only the parts it found, the rest default.
        let text = r#"{
            "summary": {"scenario_name": "paper", "scenario_hash": "ab"},
            "operation": {"Present": {"states": [1, 2], "runs": [[1, 0.0, 120.5], [2, 120.5, 300.0]]}},
            "band": {"Missing": "profiles.csv not found"}
        }"#;
        let inputs: ReportInputs = serde_json::from_str(text).expect("parse");
        assert_eq!(inputs.summary.scenario_name, "paper");
        assert_eq!(
            inputs.band,
            Input::Missing("profiles.csv not found".to_owned())
        );
        assert_eq!(inputs.profiles, Input::Missing("not provided".to_owned()));
        assert_eq!(inputs.settings, ReportSettings::default());
        match &inputs.operation {
            Input::Present(t) => assert_eq!(t.runs[1], (2, 120.5, 300.0)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn missing_font_error_tells_the_user_what_to_install() {
        let e = ReportError::Font {
            message: "font family `sans-serif`: no font found".to_owned(),
        };
        let text = e.to_string();
        assert!(
            text.contains("DejaVu") && text.contains("sans-serif"),
            "{text}"
        );
        // On this machine DejaVu is installed, so the check passes.
        check_font().expect("DejaVu Sans is installed under /usr/share/fonts");
    }

    #[test]
    fn sweep_fields_map_onto_grids_in_mn_per_m() {
        use crate::sweep::output::PointFields;
        let point = |i: u32, sx: f64, sy: f64, m: Option<f64>| PointFields {
            grid_index: i,
            s_x_n_per_m: sx,
            s_y_n_per_m: sy,
            n: 4,
            failed: 0,
            censored: 0,
            mean_mu_km: m,
            deviation_mu_km: m.map(|m| 0.1 * m),
            standard_error_km: None,
            mean_mu_k_km: [None; 4],
            reached_k: [0; 4],
            governing_share: [0.25, 0.75, 0.0, 0.0],
        };
        let points = vec![
            point(0, 1.0e6, 0.5e6, Some(100.0)),
            point(1, 2.0e6, 0.5e6, Some(200.0)),
            point(2, 1.0e6, 1.5e6, None),
            point(3, 2.0e6, 1.5e6, Some(400.0)),
        ];
        let (mean, dev, gov) = grids_from_fields(&points);
        assert_eq!(mean.sx_mn_per_m, vec![1.0, 2.0]);
        assert_eq!(mean.sy_mn_per_m, vec![0.5, 1.5]);
        assert_eq!(mean.values[0], vec![100.0, 200.0]);
        assert!(mean.values[1][0].is_nan());
        assert_eq!(mean.values[1][1], 400.0);
        assert_eq!(dev.values[1][1], 40.0);
        assert_eq!(gov.shares[1][1], [0.25, 0.75, 0.0, 0.0]);
    }
}
