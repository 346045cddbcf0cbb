//! Scenario errors, written for the user: every one names the file, the TOML key and
//! the offending value.

use std::path::PathBuf;

use thiserror::Error;

/// A scenario that could not be read, parsed or accepted.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("{}: cannot read scenario: {cause}", path.display())]
    Read {
        path: PathBuf,
        /// Shown in the message (not chained, so the CLI prints it once).
        cause: std::io::Error,
    },
    /// TOML syntax, a value of the wrong type, or an unknown key.
    #[error("{origin}: line {line}, column {column}{}{}: {message}", table.as_ref().map(|t| format!(" (in {t})")).unwrap_or_default(), key.as_ref().map(|k| format!(", key `{k}`")).unwrap_or_default())]
    Parse {
        origin: String,
        line: usize,
        column: usize,
        /// The enclosing table header as written (`[sweep]`), when there is one.
        table: Option<String>,
        /// The key whose value is wrong, when the error lies in a `key = value` line's
        /// value.
        key: Option<String>,
        message: String,
    },
    /// A value that parses but is not acceptable.
    #[error("{origin}: {invalid}")]
    Invalid {
        origin: String,
        invalid: Box<Invalid>,
    },
    #[error("unknown built-in scenario `{name}` (built-in: {known})")]
    UnknownBuiltin { name: String, known: String },
    #[error("{origin}: cannot serialise the scenario: {message}")]
    Serialize { origin: String, message: String },
}

/// One unacceptable value: the TOML key that holds it and what is wrong with it.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{key} {problem}")]
pub struct Invalid {
    /// TOML path, arrays indexed from 0 as in `operation.transition[2]`.
    pub key: String,
    pub problem: Problem,
}

impl Invalid {
    pub fn new(key: impl Into<String>, problem: Problem) -> Self {
        Self {
            key: key.into(),
            problem,
        }
    }
}

/// The value to 12 decimals: enough beside the 1e-9 tolerance, and without the
/// binary-rounding tail of a sum such as 0.05 + 0.9.
fn round12(x: f64) -> f64 {
    if x.is_finite() {
        (x * 1e12).round() / 1e12
    } else {
        x
    }
}

/// What is wrong with a scenario value.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum Problem {
    #[error("(from state {state}) sums to {}, not 1 (tolerance 1e-9)", round12(*sum))]
    RowSum { state: usize, sum: f64 },
    #[error("= {value} is not a probability: it must be finite and in [0, 1]")]
    Probability { value: f64 },
    #[error("is not a distribution function: {reason}")]
    NotDistribution { reason: String },
    #[error(
        "is 0 but the transition probability is {probability} > 0: give \"step1\" or a list of F values"
    )]
    MissingDistribution { probability: f64 },
    #[error("names unknown line `{name}` (lines: {known})")]
    UnknownLine { name: String, known: String },
    #[error("names unknown node `{name}` (nodes: {known})")]
    UnknownNode { name: String, known: String },
    #[error("= `{name}` is defined twice")]
    Duplicate { name: String },
    #[error("= {value} is negative: {quantity} must be positive")]
    Negative { value: f64, quantity: &'static str },
    #[error("= {value}: {quantity} must be positive and finite")]
    NotPositive { value: f64, quantity: &'static str },
    #[error("= {value} is not finite")]
    NotFinite { value: f64 },
    #[error("= [{nx}, {ny}] is an empty grid: each axis needs at least one point")]
    EmptyGrid { nx: usize, ny: usize },
    #[error("= 0: at least one seed is needed")]
    NoSeeds,
    #[error("has min = {min} ≥ max = {max}: the stiffness domain E is empty")]
    EmptyDomain { min: f64, max: f64 },
    #[error("= {value} lies outside the domain E [{min}, {max}]")]
    OutsideDomain { value: f64, min: f64, max: f64 },
    #[error("has {found} entries, expected {expected} (one per state)")]
    Dimension { expected: usize, found: usize },
    #[error("= {value} is not a state number (states are 1..={count})")]
    StateOutOfRange { value: usize, count: usize },
    #[error(
        "> 0 lets state {from} (ending at {end}) be followed by state {to} (starting at {start}): the vehicle cannot jump"
    )]
    Disconnected {
        from: usize,
        end: String,
        to: usize,
        start: String,
    },
    #[error("must give exactly one of `sections` and `histogram`")]
    LineComposition,
    #[error("= {value} does not increase (previous {previous})")]
    NotIncreasing { value: f64, previous: f64 },
    #[error("= {value} exceeds the distance cap sweep.distance_cap_km = {cap}")]
    BeyondCap { value: f64, cap: f64 },
    #[error("= \"{name}\": file {} does not exist (and `{name}` is no built-in {kind} profile: {known})", resolved.display())]
    ProfileNotFound {
        name: String,
        resolved: PathBuf,
        kind: &'static str,
        known: &'static str,
    },
    #[error("is invalid: {reason}")]
    Rejected { reason: String },
    #[error("is empty: at least one {what} is needed")]
    Empty { what: &'static str },
}
