//! The dynamics behind [`SectionWearModel`]: contact tables of the current profiles
//! (built when a load is first computed with them, shared between wheelsets whose
//! profiles are equal), then
//! one run of the vehicle–track model per section kind and direction
//! ([`crate::wear::section::run_section`]), mapped onto the vehicle's wheels.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::MileageError;
use super::run::SectionWearModel;
use crate::contact::geometry::{TableSettings, TrackGeometry, build_table};
use crate::contact::hertz::Material;
use crate::contact::table::WheelsetContactTable;
use crate::profile::Profile;
use crate::track::section::SectionKind;
use crate::track::settings::TrackDynamics;
use crate::vehicle::model::VehicleState;
use crate::vehicle::params::VehicleParams;
use crate::wear::laws::{WearLaw, WearLawConfig};
use crate::wear::section::{ProfileGrid, SectionInput, SectionRunSettings, run_section};
use crate::wear::step::{Orientation, WheelWearLoads};

/// Everything of the wear model but the vehicle and the profiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WearModelSettings {
    pub track_geometry: TrackGeometry,
    pub material: Material,
    pub table: TableSettings,
    pub track: TrackDynamics,
    pub wear_law: WearLawConfig,
    pub section: SectionRunSettings,
    /// Constant torque on every wheelset, N·m; default −200 (rolling resistance and
    /// journal friction of about 1.5 ‰ of a 12 t axle load at r = 0.46 m, Davis-type
    /// coach resistance; an assumption, the paper gives no value). Negative = braking
    /// sense.
    pub torque_nm: f64,
    /// Continue a section kind from the end state of its previous run instead of the
    /// solved steady curving state (default false: the steady start is cheaper to trust
    /// after the profiles have changed).
    pub continue_from_previous: bool,
}

impl Default for WearModelSettings {
    fn default() -> Self {
        Self {
            track_geometry: TrackGeometry::default(),
            material: Material::default(),
            table: TableSettings::default(),
            track: TrackDynamics::default(),
            wear_law: WearLawConfig::default(),
            section: SectionRunSettings::default(),
            torque_nm: -200.0,
            continue_from_previous: false,
        }
    }
}

/// The section wear model of the real dynamics.
pub struct DynamicsWearModel {
    vehicle: VehicleParams,
    rail: Profile,
    settings: WearModelSettings,
    law: Box<dyn WearLaw>,
    shear_modulus_pa: f64,
    grid: Option<ProfileGrid>,
    /// The current profiles (vehicle order); tables are built from them lazily, on the
    /// first load of each orientation that is actually computed.
    wheels: Vec<Profile>,
    /// Tables built for the current profiles, with the (left, right) vehicle wheels of
    /// each; equal profile pairs share one table.
    tables: Vec<((usize, usize), WheelsetContactTable)>,
    /// Indices into `tables` in running order for the forward and reversed vehicle.
    forward: Option<[usize; 4]>,
    reversed: Option<[usize; 4]>,
    seeds: BTreeMap<(SectionKind, Orientation), u64>,
    default_seed: u64,
    ends: BTreeMap<(SectionKind, Orientation), VehicleState>,
    /// Section runs and tables built so far (for benchmarks and reports).
    pub section_runs: usize,
    pub tables_built: usize,
    pub sampled_m: f64,
}

impl DynamicsWearModel {
    /// `seeds` gives the irregularity seed of every (kind, orientation) that will be run
    /// (derived from the realization seed by the caller); others use `default_seed`.
    pub fn new(
        vehicle: VehicleParams,
        rail: Profile,
        settings: WearModelSettings,
        seeds: BTreeMap<(SectionKind, Orientation), u64>,
        default_seed: u64,
    ) -> Result<Self, MileageError> {
        settings
            .wear_law
            .validate()
            .map_err(|e| MileageError::Model(format!("wear law: {e}")))?;
        let law = settings.wear_law.build();
        let shear_modulus_pa = settings.material.shear_modulus_pa();
        Ok(Self {
            vehicle,
            rail,
            settings,
            law,
            shear_modulus_pa,
            grid: None,
            wheels: Vec::new(),
            tables: Vec::new(),
            forward: None,
            reversed: None,
            seeds,
            default_seed,
            ends: BTreeMap::new(),
            section_runs: 0,
            tables_built: 0,
            sampled_m: 0.0,
        })
    }
}

impl DynamicsWearModel {
    /// The tables of `orientation` in running order, built now if the current profiles
    /// have none yet. Forward wheelset w = vehicle wheels (2w, 2w+1); the reversed
    /// running wheelset w' is the vehicle's wheelset 3 − w' with its wheels swapped.
    fn tables_for(&mut self, orientation: Orientation) -> Result<[usize; 4], MileageError> {
        let have = match orientation {
            Orientation::Forward => self.forward,
            Orientation::Reversed => self.reversed,
        };
        if let Some(ix) = have {
            return Ok(ix);
        }
        let mut ix = [0; 4];
        for (w, slot) in ix.iter_mut().enumerate() {
            let (l, r) = match orientation {
                Orientation::Forward => (2 * w, 2 * w + 1),
                Orientation::Reversed => (2 * (3 - w) + 1, 2 * (3 - w)),
            };
            let wheels = &self.wheels;
            let same = self.tables.iter().position(|((bl, br), _)| {
                wheels[*bl].z_mm() == wheels[l].z_mm() && wheels[*br].z_mm() == wheels[r].z_mm()
            });
            *slot = match same {
                Some(k) => k,
                None => {
                    let t = build_table(
                        &self.wheels[l],
                        &self.wheels[r],
                        &self.rail,
                        &self.settings.track_geometry,
                        &self.settings.material,
                        &self.settings.table,
                    )
                    .map_err(|e| MileageError::Model(format!("contact table: {e}")))?;
                    self.tables_built += 1;
                    self.tables.push(((l, r), t));
                    self.tables.len() - 1
                }
            };
        }
        match orientation {
            Orientation::Forward => self.forward = Some(ix),
            Orientation::Reversed => self.reversed = Some(ix),
        }
        Ok(ix)
    }
}

impl SectionWearModel for DynamicsWearModel {
    fn set_profiles(&mut self, wheels: &[Profile]) -> Result<(), MileageError> {
        if wheels.len() != 8 {
            return Err(MileageError::Model(format!(
                "the vehicle has 4 wheelsets (8 wheels), got {} wheel profiles",
                wheels.len()
            )));
        }
        self.grid = Some(ProfileGrid::of(&wheels[0]));
        // Contact tables (~5 ms each) wait for the first load that is really computed.
        self.wheels = wheels.to_vec();
        self.tables.clear();
        self.forward = None;
        self.reversed = None;
        Ok(())
    }

    fn wear_load(
        &mut self,
        kind: &SectionKind,
        orientation: Orientation,
    ) -> Result<WheelWearLoads, MileageError> {
        let Some(grid) = self.grid else {
            return Err(MileageError::Model(
                "wear load requested before the profiles were set".into(),
            ));
        };
        let ix = self.tables_for(orientation)?;
        let tables = ix.map(|k| &self.tables[k].1);
        let section = kind.section(self.settings.section.distance_m);
        let key = (*kind, orientation);
        let seed = self.seeds.get(&key).copied().unwrap_or(self.default_seed);
        let input = SectionInput {
            section: &section,
            tables,
            vehicle: &self.vehicle,
            track: &self.settings.track,
            wear_law: self.law.as_ref(),
            shear_modulus_pa: self.shear_modulus_pa,
            grid,
            torque_nm: self.settings.torque_nm,
            seed,
        };
        let start = if self.settings.continue_from_previous {
            self.ends.get(&key)
        } else {
            None
        };
        let run = run_section(&input, &self.settings.section, start).map_err(|e| {
            MileageError::Model(format!(
                "section R = {} m, {:?}, {} km/h, {orientation:?}: {e}",
                kind.radius_m().map_or("inf".to_string(), |r| r.to_string()),
                kind.direction(),
                kind.speed_kmh()
            ))
        })?;
        self.section_runs += 1;
        self.sampled_m += run.sampled_m;
        if self.settings.continue_from_previous {
            self.ends.insert(key, run.end_state.clone());
        }
        let load = run
            .load
            .to_vehicle_order(orientation == Orientation::Reversed);
        Ok(WheelWearLoads {
            y0_mm: load.y0_mm,
            dy_mm: load.dy_mm,
            wear_mg_per_m: load.wear_mg_per_m,
            max_rail_curvature_per_mm: load.max_rail_curvature_per_mm,
        })
    }
}
