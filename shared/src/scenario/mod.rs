//! The scenario: one TOML file that describes a whole study — vehicle, profiles,
//! network, operation process and the stiffness sweep. Unknown keys are rejected (a
//! typo must never be silently ignored) and every value is checked on loading; errors
//! name the file, the TOML key and the value.
//!
//! Tables owned by other modules (`[track]` geometry, `[wear]` law, `[limits]`
//! permitted dimensions, `[dynamics]` settings, `[smoothing]`, `[contact]`) are one
//! `#[serde(default)] pub <name>: <Type>` field each on [`Scenario`]; adding another is
//! a one-line change (plus `skip_serializing_if` at its default, as `[smoothing]` has,
//! when it must not change the hash of the scenarios written before it).

pub mod error;
mod hash;
mod sweep;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

pub use error::{Invalid, Problem, ScenarioError};
pub use sweep::{Domain, Stiffness, SweepSpec};

use crate::contact::geometry::TrackGeometry;
use crate::contact::geometry::{ContactSettings, GeometryError};
use crate::mileage::limits::PermittedDimensions;
use crate::network::{Network, NetworkSpec, OperationModel, OperationSpec};
use crate::vehicle::model::DynamicsSettings;
use crate::vehicle::params::VehicleParams;
use crate::wear::laws::{WearLawConfig, WearLawError};
use crate::wear::smoothing::SmoothingSettings;

/// The built-in scenario of the paper's Fig. 6 network, as a commented TOML file.
pub const PAPER_TOML: &str = include_str!("../../scenarios/paper.toml");

/// Names of the built-in scenarios.
pub const BUILTIN: &[&str] = &["paper"];

/// A whole study, checked.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The vehicle (default: Manchester benchmark vehicle 1).
    #[serde(default)]
    pub vehicle: VehicleParams,
    #[serde(default)]
    pub profiles: ProfilesSpec,
    pub network: NetworkSpec,
    pub operation: OperationSpec,
    #[serde(default)]
    pub sweep: SweepSpec,
    /// Track and wheelset dimensions that position the profiles.
    #[serde(default)]
    pub track: TrackGeometry,
    /// Wear law and its coefficients (default: the paper's energy law).
    #[serde(default)]
    pub wear: WearLawConfig,
    /// Permitted profile dimensions (Fig. 4).
    #[serde(default)]
    pub limits: PermittedDimensions,
    /// Numerical settings of the vehicle–track dynamics.
    #[serde(default)]
    pub dynamics: DynamicsSettings,
    /// Smoothing of the worn profiles (paper section 2.4). Left out of the canonical
    /// form while it holds the defaults, so that scenarios written before the table
    /// existed keep their hash (and their sweep directories resume).
    #[serde(default, skip_serializing_if = "is_default_smoothing")]
    pub smoothing: SmoothingSettings,
    /// The contact tables' conformal cut; left out of the canonical form at its
    /// defaults, as `[smoothing]`.
    #[serde(default, skip_serializing_if = "is_default_contact")]
    pub contact: ContactSettings,
    #[serde(skip)]
    derived: Derived,
}

/// A table's own check failing at `key`, its message as the reason.
fn rejected(key: String, e: &dyn std::fmt::Display) -> Invalid {
    Invalid::new(
        key,
        Problem::Rejected {
            reason: e.to_string(),
        },
    )
}

/// Revision of the defaults that the canonical form leaves out (tables such as
/// `[smoothing]` and `[contact]` are omitted at their defaults, so a changed default
/// changes samples without changing the text): raised with every such change. 1 is
/// every build before 2026-12-17's smoothing length of 4 mm (their physics hash was
/// the bare canonical form); 2 is that length; 3 the load-reuse tolerance of 0.1 mm
/// (was 0.02 mm); 4 the early stop against the step's mean wear rate
/// (`sweep.early_stop_at_mean_rate`, 2026-12-21); 5 the steady curving solve that
/// settles the body statically (every run starts from a state a few µm away); 6 the
/// load updates sampling 50 m each on consecutive track (`sweep.continued_sample_m`);
/// 7 the contact tables' faster searches (the flange clearance's minimum by its slope,
/// one Newton step on the gauge side, splines evaluated with 1/h: tables equal to
/// ~1e-8 mm, realizations that diverge from there); 8 the load updates sampling 25 m
/// each; 9 the contact tables whose samples are solved when first read, each ending on
/// the lowest contact at its roll, and the load reuse judged by the rate the profiles
/// moved at before the load (not by the move its own wear drives); 10 the tread scans
/// that find the lowest point between nodes and at the tread part's ends (revision 9
/// missed it by up to 0.17 mm on worn flange roots), the roll iteration that starts
/// again from a scan that undercut its contacts, and Newton's method for the searches
/// near the last contact; 11 the smoothing's arc push that ends where it has stalled
/// (`smoothing.push_stall_sweeps`), and section runs that no longer read the contacts
/// at their ends for an energy nobody asked for (whose samples then started the next
/// table's solves), and table solves that start from a start handed on over the tables
/// that did not solve their sample, or from a solved neighbour's; 12 the hot loops'
/// quotients by constants and by the table and irregularity steps made products with
/// their reciprocals, and the flange friction's direction with one quotient by |v|
/// instead of two (the same formulas, rounded differently in the last bit, so the
/// realizations diverge from there); 13 the load updates sampling 12.5 m each after a
/// 5 m lead-in (`sweep.continued_sample_m`, `sweep.continued_lead_in_m`); 14 that
/// lead-in on a 5 ms step (`sweep.continued_lead_in_time_step_s`) and the contact
/// tables' midpoint samples made from their neighbours where no contact jumps between
/// them (`contact.table_midpoint_tolerance_mm`); 15 the reversed vehicle's loads taken
/// from the forward runs of the other hand while the profiles are fore-aft symmetric
/// and the step runs both directions alike (`sweep.mirror_reversed_runs`: a line's
/// results change, the operation process's realizations are the same bit for bit).
pub const MODEL_REVISION: u32 = 15;

fn is_default_smoothing(s: &SmoothingSettings) -> bool {
    *s == SmoothingSettings::default()
}

fn is_default_contact(c: &ContactSettings) -> bool {
    *c == ContactSettings::default()
}

/// What loading derives from the tables (not part of the file, not hashed).
#[derive(Clone, Debug, Default)]
struct Derived {
    origin: String,
    base_dir: PathBuf,
    warnings: Vec<String>,
    network: Option<Arc<Network>>,
    model: Option<Arc<OperationModel>>,
}

/// `[profiles]`: wheel and rail profile, each a built-in name or a file path (relative
/// paths are taken from the scenario file's directory).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfilesSpec {
    /// Built-in `s1002`, or a path.
    #[serde(default = "default_wheel")]
    pub wheel: String,
    /// Built-in `uic60` (alias `60e1`), or a path.
    #[serde(default = "default_rail")]
    pub rail: String,
}

fn default_wheel() -> String {
    "s1002".into()
}
fn default_rail() -> String {
    "uic60".into()
}

impl Default for ProfilesSpec {
    fn default() -> Self {
        Self {
            wheel: default_wheel(),
            rail: default_rail(),
        }
    }
}

/// Where a profile comes from, resolved.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ProfileSource {
    /// A built-in profile, by canonical name (`s1002`, `uic60`).
    Builtin(&'static str),
    /// A profile file, path resolved against the scenario's directory.
    File(PathBuf),
}

const WHEEL_BUILTINS: &[(&str, &str)] = &[("s1002", "s1002")];
const RAIL_BUILTINS: &[(&str, &str)] = &[("uic60", "uic60"), ("60e1", "uic60")];

fn resolve_profile(name: &str, builtins: &[(&str, &'static str)], base: &Path) -> ProfileSource {
    let lower = name.to_ascii_lowercase();
    match builtins.iter().find(|(alias, _)| *alias == lower) {
        Some((_, canonical)) => ProfileSource::Builtin(canonical),
        None => ProfileSource::File(base.join(name)),
    }
}

impl Scenario {
    /// Parses and checks a scenario; `origin` names it in messages (usually the file
    /// name). Relative profile paths are taken from the current directory.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        Self::parse(text, origin, PathBuf::from("."))
    }

    /// Reads, parses and checks a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|cause| ScenarioError::Read {
            path: path.to_path_buf(),
            cause,
        })?;
        let base = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::parse(&text, &path.display().to_string(), base)
    }

    /// The built-in scenario of the paper (Fig. 6, eq 18, eq 20).
    pub fn paper() -> Self {
        Self::from_toml_str(PAPER_TOML, "paper.toml")
            .expect("the built-in paper scenario is valid (checked by its tests)")
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        match name {
            "paper" => Ok(Self::paper()),
            _ => Err(ScenarioError::UnknownBuiltin {
                name: name.into(),
                known: BUILTIN.join(", "),
            }),
        }
    }

    /// A built-in name (`paper`) or a file path.
    pub fn from_name_or_path(arg: &str) -> Result<Self, ScenarioError> {
        if BUILTIN.contains(&arg) {
            Self::builtin(arg)
        } else {
            Self::load(Path::new(arg))
        }
    }

    fn parse(text: &str, origin: &str, base_dir: PathBuf) -> Result<Self, ScenarioError> {
        let mut s: Self = toml::from_str(text).map_err(|e| parse_error(&e, text, origin))?;
        s.derived.origin = origin.to_string();
        s.derived.base_dir = base_dir;
        s.check()?;
        for w in &s.derived.warnings {
            tracing::warn!("{origin}: {w}");
        }
        Ok(s)
    }

    /// Checks every table and derives the network and the operation model. Call it
    /// again after changing a loaded scenario's fields.
    pub fn check(&mut self) -> Result<(), ScenarioError> {
        let origin = self.derived.origin.clone();
        let invalid = |invalid| ScenarioError::Invalid {
            origin: origin.clone(),
            invalid: Box::new(invalid),
        };
        self.check_vehicle().map_err(invalid)?;
        self.check_profiles().map_err(invalid)?;
        self.check_physics_tables().map_err(invalid)?;
        let network = Network::from_spec(&self.network).map_err(invalid)?;
        let (model, warnings) = OperationModel::new(&network, &self.operation).map_err(invalid)?;
        self.sweep
            .check(self.vehicle_stiffness())
            .map_err(invalid)?;
        self.derived.network = Some(Arc::new(network));
        self.derived.model = Some(Arc::new(model));
        self.derived.warnings = warnings;
        Ok(())
    }

    fn check_vehicle(&self) -> Result<(), Invalid> {
        let v = &self.vehicle;
        let positive = [
            ("vehicle.body.mass_kg", v.body.mass_kg),
            ("vehicle.bogie.mass_kg", v.bogie.mass_kg),
            ("vehicle.wheelset.mass_kg", v.wheelset.mass_kg),
            (
                "vehicle.primary.x.stiffness_n_per_m",
                v.primary.x.stiffness_n_per_m,
            ),
            (
                "vehicle.primary.y.stiffness_n_per_m",
                v.primary.y.stiffness_n_per_m,
            ),
            (
                "vehicle.primary.z.stiffness_n_per_m",
                v.primary.z.stiffness_n_per_m,
            ),
            (
                "vehicle.secondary.x.stiffness_n_per_m",
                v.secondary.x.stiffness_n_per_m,
            ),
            (
                "vehicle.secondary.y.stiffness_n_per_m",
                v.secondary.y.stiffness_n_per_m,
            ),
            (
                "vehicle.secondary.z.stiffness_n_per_m",
                v.secondary.z.stiffness_n_per_m,
            ),
            ("vehicle.wheel_radius_m", v.wheel_radius_m),
            ("vehicle.semi_wheelbase_m", v.semi_wheelbase_m),
        ];
        for (key, value) in positive {
            if value < 0.0 {
                return Err(Invalid::new(
                    key,
                    Problem::Negative {
                        value,
                        quantity: "a vehicle mass, stiffness or dimension",
                    },
                ));
            }
            if !(value.is_finite() && value > 0.0) {
                return Err(Invalid::new(
                    key,
                    Problem::NotPositive {
                        value,
                        quantity: "a vehicle mass, stiffness or dimension",
                    },
                ));
            }
        }
        Ok(())
    }

    fn check_physics_tables(&self) -> Result<(), Invalid> {
        let t = &self.track;
        for (key, value) in [
            ("track.gauge_mm", t.gauge_mm),
            ("track.back_to_back_mm", t.back_to_back_mm),
            ("track.nominal_radius_mm", t.nominal_radius_mm),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Invalid::new(
                    key,
                    Problem::NotPositive {
                        value,
                        quantity: "a track dimension",
                    },
                ));
            }
        }
        for (key, value) in [
            ("track.gauge_depth_mm", t.gauge_depth_mm),
            ("track.rail_inclination", t.rail_inclination),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(Invalid::new(
                    key,
                    Problem::Rejected {
                        reason: format!("{value} must be finite and non-negative"),
                    },
                ));
            }
        }
        self.wear.validate().map_err(|e| {
            let key = match &e {
                WearLawError::BadCoefficient { field, .. } => format!("wear.{field}"),
                _ => "wear".to_string(),
            };
            rejected(key, &e)
        })?;
        self.limits
            .check()
            .map_err(|e| rejected(format!("limits.{}", e.field), &e))?;
        self.smoothing
            .check()
            .map_err(|e| rejected(format!("smoothing.{}", e.field), &e))?;
        self.contact.check().map_err(|e| {
            let key = match &e {
                GeometryError::BadSetting { field, .. } => format!("contact.{field}"),
                _ => "contact".to_string(),
            };
            rejected(key, &e)
        })?;
        let d = &self.dynamics;
        if !(d.time_step_s.is_finite() && d.time_step_s > 0.0) {
            return Err(Invalid::new(
                "dynamics.time_step_s",
                Problem::NotPositive {
                    value: d.time_step_s,
                    quantity: "the time step",
                },
            ));
        }
        let value = d.jacobian_refresh_s;
        let key = "dynamics.jacobian_refresh_s";
        if !value.is_finite() {
            return Err(Invalid::new(key, Problem::NotFinite { value }));
        }
        if value < 0.0 {
            return Err(Invalid::new(
                key,
                Problem::Negative {
                    value,
                    quantity: "the longest reuse of the Jacobians (0: every step)",
                },
            ));
        }
        Ok(())
    }

    fn check_profiles(&self) -> Result<(), Invalid> {
        for (key, name, kind, known) in [
            ("profiles.wheel", &self.profiles.wheel, "wheel", "s1002"),
            ("profiles.rail", &self.profiles.rail, "rail", "uic60, 60e1"),
        ] {
            let source = if kind == "wheel" {
                self.wheel_profile()
            } else {
                self.rail_profile()
            };
            if let ProfileSource::File(path) = source
                && !path.is_file()
            {
                return Err(Invalid::new(
                    key,
                    Problem::ProfileNotFound {
                        name: name.clone(),
                        resolved: path,
                        kind,
                        known,
                    },
                ));
            }
        }
        Ok(())
    }

    /// The vehicle's own axle-box guidance stiffness (s_x, s_y).
    pub fn vehicle_stiffness(&self) -> Stiffness {
        Stiffness {
            sx_mn_per_m: self.vehicle.primary.x.stiffness_n_per_m * 1e-6,
            sy_mn_per_m: self.vehicle.primary.y.stiffness_n_per_m * 1e-6,
        }
    }

    /// The reference stiffness of the sweep (default: the vehicle's own).
    pub fn reference_stiffness(&self) -> Stiffness {
        self.sweep
            .reference
            .unwrap_or_else(|| self.vehicle_stiffness())
    }

    /// The wheel profile, resolved.
    pub fn wheel_profile(&self) -> ProfileSource {
        resolve_profile(&self.profiles.wheel, WHEEL_BUILTINS, &self.derived.base_dir)
    }

    /// The rail profile, resolved.
    pub fn rail_profile(&self) -> ProfileSource {
        resolve_profile(&self.profiles.rail, RAIL_BUILTINS, &self.derived.base_dir)
    }

    /// The name the scenario was loaded under (file path or `paper.toml`).
    pub fn origin(&self) -> &str {
        &self.derived.origin
    }

    /// Warnings found while checking (also logged through `tracing`).
    pub fn warnings(&self) -> &[String] {
        &self.derived.warnings
    }

    /// The network, checked.
    pub fn network_graph(&self) -> &Network {
        self.derived
            .network
            .as_deref()
            .expect("a Scenario only exists checked (see Scenario::check)")
    }

    /// The semi-Markov operation process, checked and ready to sample.
    pub fn operation_model(&self) -> &OperationModel {
        self.derived
            .model
            .as_deref()
            .expect("a Scenario only exists checked (see Scenario::check)")
    }

    /// The scenario re-serialised with every default filled in (the canonical form).
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|e| ScenarioError::Serialize {
            origin: self.derived.origin.clone(),
            message: e.to_string(),
        })
    }

    /// The scenario with every default filled in, tables left out of the canonical form
    /// at their defaults included (`scenario show --full`).
    pub fn to_full_toml_string(&self) -> Result<String, ScenarioError> {
        let mut text = self.to_toml_string()?;
        // The update and reuse knobs of [sweep] are left out of the canonical form at
        // their defaults (old sweep directories keep their hash); a user reading the
        // full form should still see them.
        let sweep = &self.sweep;
        let defaults = SweepSpec::default();
        // (key, the value as TOML, whether it is the default)
        let f = |key, value: f64, default: f64| (key, format!("{value:?}"), value == default);
        let b = |key, value: bool, default: bool| (key, value.to_string(), value == default);
        let numerics: String = [
            f(
                "max_update_depth_mm",
                sweep.max_update_depth_mm,
                defaults.max_update_depth_mm,
            ),
            f(
                "update_tolerance_mm",
                sweep.update_tolerance_mm,
                defaults.update_tolerance_mm,
            ),
            f(
                "reuse_tolerance_mm",
                sweep.reuse_tolerance_mm,
                defaults.reuse_tolerance_mm,
            ),
            f(
                "continued_sample_m",
                sweep.continued_sample_m,
                defaults.continued_sample_m,
            ),
            f(
                "continued_lead_in_m",
                sweep.continued_lead_in_m,
                defaults.continued_lead_in_m,
            ),
            f(
                "continued_lead_in_time_step_s",
                sweep.continued_lead_in_time_step_s,
                defaults.continued_lead_in_time_step_s,
            ),
            b(
                "early_stop_at_mean_rate",
                sweep.early_stop_at_mean_rate,
                defaults.early_stop_at_mean_rate,
            ),
            b(
                "mirror_reversed_runs",
                sweep.mirror_reversed_runs,
                defaults.mirror_reversed_runs,
            ),
        ]
        .into_iter()
        .filter(|(_, _, at_default)| *at_default)
        .map(|(key, value, _)| format!("{key} = {value}\n"))
        .collect();
        if let Some(at) = text.find("[sweep]\n") {
            text.insert_str(at + "[sweep]\n".len(), &numerics);
        }
        let serialize = |t: Result<String, toml::ser::Error>| {
            t.map_err(|e| ScenarioError::Serialize {
                origin: self.derived.origin.clone(),
                message: e.to_string(),
            })
        };
        if is_default_smoothing(&self.smoothing) {
            text.push_str("\n[smoothing]\n");
            text.push_str(&serialize(toml::to_string(&self.smoothing))?);
        }
        if is_default_contact(&self.contact) {
            text.push_str("\n[contact]\n");
            text.push_str(&serialize(toml::to_string(&self.contact))?);
        }
        Ok(text)
    }

    /// A stable content hash of the canonical form: FNV-1a 64 (not cryptographic: it
    /// detects a changed scenario, it does not resist forgery), as 16 hex digits.
    pub fn hash_hex(&self) -> Result<String, ScenarioError> {
        Ok(hash::fnv1a64_hex(self.to_toml_string()?.as_bytes()))
    }

    /// Like [`Self::hash_hex`] but blind to `sweep.grid` and `sweep.seeds`: two
    /// scenarios with the same physics hash give the same sample for the same
    /// stiffness and seed, so a sweep may be extended with more seeds or points. It
    /// also carries [`MODEL_REVISION`], so a sweep directory of a build whose defaults
    /// gave other samples is refused instead of mixed.
    pub fn physics_hash_hex(&self) -> Result<String, ScenarioError> {
        let mut s = self.clone();
        let d = SweepSpec::default();
        s.sweep.grid = d.grid;
        s.sweep.seeds = d.seeds;
        let text = s.to_toml_string()? + &format!("\n# model revision {MODEL_REVISION}\n");
        Ok(hash::fnv1a64_hex(text.as_bytes()))
    }
}

fn parse_error(e: &toml::de::Error, text: &str, origin: &str) -> ScenarioError {
    let offset = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let table = text[..line_end]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| {
            let end = l.rfind(']').map(|i| i + 1).unwrap_or(l.len());
            l[..end].to_string()
        });
    // A wrongly typed value: its span starts after the `=` of its own line.
    let key = text[line_start..line_end]
        .find('=')
        .filter(|eq| line_start + eq < offset)
        .map(|eq| text[line_start..line_start + eq].trim().to_string())
        .filter(|k| {
            !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        });
    ScenarioError::Parse {
        origin: origin.to_string(),
        line,
        column,
        table,
        key,
        message: e.message().trim().replace('\n', " "),
    }
}

#[cfg(test)]
mod tests;
