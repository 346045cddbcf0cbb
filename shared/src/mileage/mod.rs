//! Mileage performance (the paper's sections 2.4–2.5 and 5): wear the wheel profiles
//! step by step until one of the four permitted dimensions is exhausted; the distance
//! covered is the mileage M = min_k μ_k. On a specified line the lengths run per step
//! follow from the line's composition; under stochastic operation from the network's
//! operation process. [`optimize`] maximises M over the stiffness domain (eq 11).

pub mod limits;
pub mod line;
pub mod model;
pub mod optimize;
pub mod report;
pub mod run;
pub mod study;

pub use limits::{Condition, Dimensions, ExhaustionTracker, PermittedDimensions};
pub use line::{TravelLength, regional_line, step_lengths};
pub use model::{DynamicsWearModel, WearModelSettings};
pub use optimize::{OptimizeResult, OptimizeSettings, Rectangle, maximize};
pub use run::{MileageResult, MileageSettings, SectionWearModel, StepRecord, wear_to_exhaustion};
pub use study::{Realization, RunCost, Study, realize};

use crate::wear::step::StepError;

/// Why a mileage run could not be completed.
#[derive(Debug, thiserror::Error)]
pub enum MileageError {
    #[error("mileage setting {field} = {value} must be {expect}")]
    Setting {
        field: &'static str,
        value: f64,
        expect: &'static str,
    },
    #[error(transparent)]
    Limits(#[from] limits::LimitsError),
    #[error(transparent)]
    SmoothingSetting(#[from] crate::wear::smoothing::SmoothingSettingError),
    #[error("no wheels to wear")]
    NoWheels,
    #[error(
        "wheel {wheel}: grid (y0 {y0_mm} mm, dy {dy_mm} mm, {len} points) differs from wheel 0's \
         (y0 {first_y0_mm} mm, dy {first_dy_mm} mm, {first_len} points)"
    )]
    WheelGrids {
        wheel: usize,
        y0_mm: f64,
        dy_mm: f64,
        len: usize,
        first_y0_mm: f64,
        first_dy_mm: f64,
        first_len: usize,
    },
    #[error("wear step: {0}")]
    Step(#[from] StepError),
    #[error("wheel {wheel}: smoothing: {message}")]
    Smoothing { wheel: usize, message: String },
    #[error("wheel {wheel}: worn profile rejected: {message}")]
    Profile { wheel: usize, message: String },
    #[error("wheel {wheel}: cannot measure the worn profile: {message}")]
    Measure { wheel: usize, message: String },
    #[error("section wear model: {0}")]
    Model(String),
    #[error("{0}")]
    Input(String),
}
