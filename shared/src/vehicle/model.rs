//! Equations of motion of the lumped-parameter track–vehicle model (paper Fig. 1,
//! section 2.2) and their fixed-step integration.
//!
//! # Degrees of freedom (26)
//! All lateral coordinates are in the track plane, positive to the right as seen in the
//! direction of travel, measured from the track centre line at the body's own position
//! along the track; yaw angles are positive when the front turns to the right and are
//! measured from the local track tangent (in a curve: from the radial direction's normal),
//! so that a perfectly radial wheelset has zero yaw.
//!
//! | index | DOF |
//! |---|---|
//! | 0, 1 | car body lateral y_c (m), yaw ψ_c (rad) |
//! | 2 + 12·i + 0, 1 | bogie frame i (0 front) lateral, yaw |
//! | 2 + 12·i + 2 + 3·k + 0, 1 | wheelset 2i+k lateral y_w (m), yaw ψ_w (rad) |
//! | 2 + 12·i + 2 + 3·k + 2 | wheelset spin-rotation perturbation θ (rad); its velocity ω is the deviation of the spin speed from V/r0 |
//! | 2 + 12·i + 8 + 2·k + side | lateral deflection of the rail mass (side 0 left, 1 right) under wheelset 2i+k, m |
//!
//! Body roll, bounce and pitch are not degrees of freedom: the vertical wheel loads are
//! quasi-static (constant on straight track, centrifugal force compensated by the cant in
//! curves with the load transfer of the unbalanced lateral acceleration), as in the paper.
//!
//! # Connections
//! - Primary, per axle box (two per wheelset, lateral semi-spacing d): lateral s_y, c_y;
//!   longitudinal s_x, c_x acting as yaw stiffness 2·s_x·d² between wheelset and frame.
//! - Secondary, per bogie side: lateral k_y with the bump stop as a piecewise-linear
//!   characteristic and parallel damper c_y; yaw stiffness 2·k_x·d_s².
//! - Rail masses: each tied to ground laterally by a spring and damper; the rail's
//!   running edge lies at irregularity + deflection.
//! - Tread contact: contact table looked up at the wheelset's shift relative to the mean
//!   of its two rails; Kalker linear creep forces saturated at μN (`contact::creep`);
//!   lateral components of the normal forces (gravitational stiffness).
//! - Flange contact: a conditional, laterally elastic and damped linear connection between
//!   wheelset and rail mass, active while the table's flange gap (corrected for the rail's
//!   own motion) is negative; friction μ·N_f opposing its own sliding velocity.
//! - A constant torque on every wheelset.
//!
//! # Integration
//! Linearly implicit (semi-implicit) Euler per bogie block. What is stiff here: the creep
//! "damping" G·a·b·C/V (≈ 8e5 N·s/m per wheelset laterally: 2–3 ms on the wheelset,
//! ≈ 0.3 ms on a 100 kg rail mass, ≈ 0.6 ms on the spin), the rail-mass springs
//! (50 MN/m on 100 kg: 700 rad/s), the flange connection (100 MN/m: 1000 rad/s on the rail
//! mass) and the primary yaw stiffness (2·s_x·d² on the wheelset: 240 rad/s). An explicit
//! scheme would need dt < 2/ω_max ≈ 0.3 ms. All of these act inside one bogie block
//! (frame + two wheelsets + four rail masses, 12 DOF), so each step assembles the block's
//! stiffness K and damping C (creep terms linear in creepage with the saturation factor
//! frozen over the step; the table's slopes give the positional creep and gravitational
//! terms) and solves (M + dt·C + dt²·K)·Δv = dt·(F − dt·K·v): L-stable for every stiff
//! mode. The forces F are evaluated every step; the block matrices and their
//! factorisation are kept for up to `jacobian_refresh_s` (20 ms, 16 steps) and made afresh
//! at once when a flange or a bump stop engages or lets go (the tread contacts'
//! linearisation is computed only by the evaluations that feed a refresh). Between
//! refreshes this is a W-method (linearly implicit Euler with an approximate Jacobian):
//! still first order and
//! stable, because between contact changes the creep coefficients (∝ N^⅔), saturation and
//! table slopes drift by a few per cent, not the factor 2 that would let a stiff mode
//! escape the implicit damping. On R 300 m … straight track, 400 m with irregularity, it
//! moves a section's wear mass by ≤ 0.3 % against refreshing every step (the scatter that
//! any rounding-level change gives on flanging curves), for 6 % of the factorisations on
//! the benchmark curve. What remains explicit is soft: secondary suspension and bump stop on the body
//! (ω < 50 rad/s) and the cross-block couplings. The step is then limited by accuracy,
//! not stability: the wheelset's kinematic mode (ω ≈ V·√(λ/(b·r0)) ≈ 15–25 rad/s) and the
//! shortest irregularity wavelength (3 m at 33 m/s: 70 rad/s) must be resolved, which
//! 1.25 ms steps do (ω·dt < 0.09). The flange impacts on the rail mass (≈ 200 Hz) are not
//! resolved at that step: implicit Euler replaces them by their quasi-static response,
//! which costs about a per cent of flange wear against dt → 0 (measured on R 300–2000 m
//! curves: 1.25 → 0.625 ms moves the section's wear mass by 0.3–1.5 %, 1.5 → 0.75 ms by
//! up to 2.5 %); the test
//! `halving_the_time_step_changes_the_section_wear_mass_by_less_than_two_percent` checks
//! the step.

use crate::contact::creep::{CreepInput, creep_forces};
use crate::contact::kalker::KalkerCoefficients;
use crate::contact::table::{WheelContact, WheelsetContactTable};
use crate::track::irregularity::Irregularity;
use crate::track::section::{CurveDirection, Section};
use crate::track::settings::TrackDynamics;
use crate::vehicle::params::VehicleParams;
use serde::{Deserialize, Serialize};

/// Number of degrees of freedom.
pub const N_DOF: usize = 26;
const BLOCK: usize = 12;
const BLOCK_START: [usize; 2] = [2, 14];
/// Standard gravity, m/s².
const GRAVITY: f64 = 9.81;
/// Cant is given over the rail-centre spacing of standard gauge, m.
const CANT_BASE_M: f64 = 1.5;

/// Numerical knobs of the dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsSettings {
    /// Fixed time step, s; default 1.25 ms. Larger steps stay stable (the stiff terms are
    /// implicit) but over-damp the rail-mass/flange impacts (≈ 200 Hz) and the short
    /// irregularity waves: halving 1.25 ms changes a flanging curve's wear mass by
    /// ≤ 1.5 %, halving 1.5 ms by up to 2.5 %; smaller steps cost proportionally more.
    pub time_step_s: f64,
    /// Regularising speed of the flange friction direction, m/s; default 0.01 m/s
    /// (far below the flange sliding speeds of 0.1–1 m/s).
    pub flange_slip_regularisation_m_per_s: f64,
    /// Smallest tread load left when a flange carries the wheel, as a share of the
    /// quasi-static wheel load; default 0.05 (below that the wheel is climbing).
    pub min_tread_load_share: f64,
    /// Longest time the block Jacobians are reused, s; default 20 ms (16 steps). They
    /// are assembled and factorised afresh after that, and whenever a flange or bump
    /// stop engages or lets go; 0 refreshes every step. In between, the steps reuse the
    /// last factorisation: a W-method (linearly implicit Euler with an approximate
    /// Jacobian), first order like the exact one and as stable while the creep and
    /// contact stiffnesses drift by far less than a factor 2, which they do between
    /// contact changes (a section's wear mass moves by ≤ 0.3 % against refreshing every
    /// step, R 300 m to straight track).
    pub jacobian_refresh_s: f64,
}

impl Default for DynamicsSettings {
    fn default() -> Self {
        Self {
            time_step_s: 1.25e-3,
            flange_slip_regularisation_m_per_s: 0.01,
            min_tread_load_share: 0.05,
            jacobian_refresh_s: 0.02,
        }
    }
}

/// Positions and velocities of all degrees of freedom (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    pub q: [f64; N_DOF],
    pub v: [f64; N_DOF],
}

impl Default for VehicleState {
    fn default() -> Self {
        Self {
            q: [0.0; N_DOF],
            v: [0.0; N_DOF],
        }
    }
}

/// Index of wheelset `w`'s lateral DOF (yaw is +1, spin rotation +2).
pub fn wheelset_dof(w: usize) -> usize {
    BLOCK_START[w / 2] + 2 + 3 * (w % 2)
}

/// Index of the rail mass under wheelset `w`, side 0 left / 1 right.
pub fn rail_dof(w: usize, side: usize) -> usize {
    BLOCK_START[w / 2] + 8 + 2 * (w % 2) + side
}

/// Index of bogie `b`'s lateral DOF (yaw is +1).
pub fn bogie_dof(b: usize) -> usize {
    BLOCK_START[b]
}

/// Tread contact of one wheel in one step (what the wear laws need).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TreadOutput {
    pub contact: WheelContact,
    pub normal_n: f64,
    pub a_m: f64,
    pub b_m: f64,
    /// Creep forces in Kalker's axes (x forward, y towards the wheel's left), N, N·m.
    pub fx_n: f64,
    pub fy_n: f64,
    pub mz_nm: f64,
    pub xi: f64,
    pub eta: f64,
    pub phi_per_m: f64,
    /// Frictional power of the creep forces (tread wear power), W.
    pub power_w: f64,
}

/// Flange contact of one wheel in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlangeOutput {
    pub active: bool,
    pub contact: WheelContact,
    /// Lateral force of the flange connection, N.
    pub lateral_n: f64,
    pub normal_n: f64,
    pub a_m: f64,
    pub b_m: f64,
    /// μ·N_f, N.
    pub friction_n: f64,
    /// Magnitude of the flange sliding velocity, m/s.
    pub sliding_m_per_s: f64,
    /// Frictional power at the flange, W.
    pub power_w: f64,
}

/// Contact results of one step, per wheel (index 2·wheelset + side) and wheelset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepContacts {
    pub tread: [TreadOutput; 8],
    pub flange: [FlangeOutput; 8],
    /// Shift of each wheelset relative to the mean of its rails, m.
    pub shift_m: [f64; 4],
    /// Yaw angle of each wheelset relative to the radial direction, rad.
    pub yaw_rad: [f64; 4],
}

/// Work done over a run, J, by kind (the energy balance of the model):
/// friction = torque + drawbar + lateral − damping − Δ(mechanical energy).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Frictional work at all contacts (tread creep and flange friction), J (≥ 0).
    pub friction_j: f64,
    /// Work of the wheelset torques, J.
    pub torque_j: f64,
    /// Work delivered by the vehicle's guided motion along the track at speed V (drawbar
    /// and the carrier motion of the contact points), J.
    pub drawbar_j: f64,
    /// Work of the lateral forces on the bodies: quasi-static centrifugal/gravity, normal
    /// force components at the treads and the flange connections, J.
    pub lateral_j: f64,
    /// Work dissipated in the suspension and rail dampers, J (≥ 0).
    pub damping_j: f64,
}

/// Why the dynamics could not be set up.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DynamicsError {
    #[error("section speed must be positive and finite, got {0} km/h")]
    BadSpeed(f64),
    #[error("curve radius must be positive and finite, got {0} m")]
    BadRadius(f64),
    #[error("time step must be positive and finite, got {0} s")]
    BadTimeStep(f64),
    #[error("vehicle parameter {field} must be positive and finite, got {value}")]
    BadVehicle { field: &'static str, value: f64 },
    #[error("track parameter {field} must be positive and finite, got {value}")]
    BadTrack { field: &'static str, value: f64 },
    #[error("jacobian_refresh_s must be zero or positive and finite, got {0} s")]
    BadRefresh(f64),
    #[error("the state diverged (non-finite values) at {0:.1} m")]
    Diverged(f64),
}

/// The assembled model for one section: parameters resolved, scratch allocated once.
pub struct VehicleModel<'a> {
    tables: [&'a WheelsetContactTable; 4],
    irregularity: &'a Irregularity,
    track: TrackDynamics,
    settings: DynamicsSettings,
    shear_modulus_pa: f64,
    perfect_track: bool,
    speed_m_per_s: f64,
    /// Signed track curvature, 1/m: positive for a right-hand curve.
    curvature_per_m: f64,
    r0_m: f64,
    /// 1/V, 1/r0 and the nominal spin V/r0, made once (the contact evaluation multiplies
    /// by them at every wheel and step).
    inv_speed_s_per_m: f64,
    inv_r0_per_m: f64,
    omega0_per_s: f64,
    mass: [f64; N_DOF],
    /// Longitudinal positions of the wheelsets relative to the body centre, m.
    x_wheelset_m: [f64; 4],
    x_bogie_m: [f64; 2],
    semi_wheelbase_m: f64,
    /// Quasi-static vertical wheel loads [wheelset][side], N.
    wheel_load_n: [[f64; 2]; 4],
    /// Lateral quasi-static (unbalanced centrifugal minus gravity) acceleration, m/s².
    lateral_accel_m_per_s2: f64,
    torque_nm: [f64; 4],
    veh: VehicleParams,
    // Scratch of one step.
    force: [f64; N_DOF],
    k_blk: [[f64; BLOCK * BLOCK]; 2],
    c_blk: [[f64; BLOCK * BLOCK]; 2],
    k_const: [[f64; BLOCK * BLOCK]; 2],
    c_const: [[f64; BLOCK * BLOCK]; 2],
    lin: Linearization,
    /// The factorised blocks of the last refresh, the step they were made for, the
    /// contact set they hold and how many steps have used them.
    factors: [BlockFactor; 2],
    factor_dt_s: f64,
    factor_contacts: u16,
    factor_age: usize,
    /// Factorisations made since the model was built.
    refreshes: usize,
    /// Pseudo-time steps of the steady solves since the model was built.
    steady_steps: usize,
    /// Set during the steady solve: the body is put on its equilibrium every step.
    static_body: bool,
    potential_j: f64,
    power: EnergyLedger,
    ledger: EnergyLedger,
}

/// Cube root of a positive finite `x` (NaN, zero, negative and infinite inputs go to
/// `f64::cbrt`): an exponent-bit first guess within 3.5 % and two Halley iterations (error
/// cubed each) give the root to 1e-14 relative (rounding of the ratios) at a fraction of
/// the library's cost — the contact patch scales with N^(1/3) at every wheel and step.
#[inline(always)]
fn fast_cbrt(x: f64) -> f64 {
    if !(x.is_normal() && x > 0.0) || x.is_infinite() {
        return x.cbrt();
    }
    // Dividing the biased exponent (with the mantissa as its fraction) by three.
    const BIAS_THIRD: u64 = 0x2A9F_7893_782D_A1CE;
    let mut y = f64::from_bits(x.to_bits() / 3 + BIAS_THIRD);
    for _ in 0..2 {
        let y3 = y * y * y;
        y *= (y3 + 2.0 * x) / (2.0 * y3 + x);
    }
    y
}

#[inline(always)]
fn add_outer(m: &mut [f64; BLOCK * BLOCK], g: &[(usize, f64)], h: &[(usize, f64)], scale: f64) {
    for &(i, gi) in g {
        for &(j, hj) in h {
            m[i * BLOCK + j] += scale * gi * hj;
        }
    }
}

/// The linearisation of one tread contact that an evaluation leaves for the block
/// Jacobians (local DOF indices within the wheelset's bogie block).
#[derive(Clone, Copy, Default)]
struct TreadLinearization {
    /// Creepage rows ξ, η, φ as (local DOF, coefficient per velocity) pairs.
    a_rows: [[(usize, f64); 2]; 3],
    /// V times the saturation factor, m/s.
    vel_sat: f64,
    /// Kalker's matrix: G·ab·c11, G·ab·c22, G·(ab)^1.5·c23, G·(ab)²·c33.
    f11: f64,
    f22: f64,
    f23: f64,
    f33: f64,
    /// ∂ξ/∂(shift) through the rolling radius, 1/m.
    dxi_ds: f64,
    /// Gravitational stiffness sg·Q·d(tan δ)/d(shift), N/m.
    gravitational_n_per_m: f64,
    wheelset: usize,
    yaw: usize,
    rails: [usize; 2],
    side: usize,
}

/// What the last evaluation leaves for the block Jacobians.
#[derive(Clone, Copy, Default)]
struct Linearization {
    tread: [TreadLinearization; 8],
    /// Penetration gradient of each engaged flange (local DOF, coefficient).
    flange: [[(usize, f64); 3]; 8],
    /// Bit 2·wheelset + side set while that flange is engaged.
    flange_active: u8,
    /// Bump-stop stiffness engaged per bogie, N/m (0 when clear).
    bump_n_per_m: [f64; 2],
}

impl Linearization {
    /// Which flanges and bump stops are engaged: a change forces a refresh.
    fn contact_set(&self) -> u16 {
        let bumps =
            (self.bump_n_per_m[0] > 0.0) as u16 | ((self.bump_n_per_m[1] > 0.0) as u16) << 1;
        self.flange_active as u16 | bumps << 8
    }
}

impl<'a> VehicleModel<'a> {
    /// Sets the model up for one section. `tables` are the wheelsets' contact tables in
    /// running order (0 = leading); `torque_nm` the constant torque on every wheelset
    /// (positive driving, negative braking or resisting).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        vehicle: &VehicleParams,
        track: &TrackDynamics,
        section: &Section,
        tables: [&'a WheelsetContactTable; 4],
        irregularity: &'a Irregularity,
        torque_nm: f64,
        shear_modulus_pa: f64,
        settings: &DynamicsSettings,
    ) -> Result<Self, DynamicsError> {
        let v = section.speed_kmh / 3.6;
        if !(v.is_finite() && v > 0.0) {
            return Err(DynamicsError::BadSpeed(section.speed_kmh));
        }
        let curvature = match section.radius_m {
            None => 0.0,
            Some(r) if r.is_finite() && r > 0.0 => match section.direction {
                CurveDirection::Right => 1.0 / r,
                CurveDirection::Left => -1.0 / r,
            },
            Some(r) => return Err(DynamicsError::BadRadius(r)),
        };
        if !(settings.time_step_s.is_finite() && settings.time_step_s > 0.0) {
            return Err(DynamicsError::BadTimeStep(settings.time_step_s));
        }
        if !(settings.jacobian_refresh_s.is_finite() && settings.jacobian_refresh_s >= 0.0) {
            return Err(DynamicsError::BadRefresh(settings.jacobian_refresh_s));
        }
        for (field, value) in [
            ("body.mass_kg", vehicle.body.mass_kg),
            ("body.izz_kg_m2", vehicle.body.izz_kg_m2),
            ("bogie.mass_kg", vehicle.bogie.mass_kg),
            ("bogie.izz_kg_m2", vehicle.bogie.izz_kg_m2),
            ("wheelset.mass_kg", vehicle.wheelset.mass_kg),
            ("wheelset.izz_kg_m2", vehicle.wheelset.izz_kg_m2),
            ("wheelset.iyy_kg_m2", vehicle.wheelset.iyy_kg_m2),
            ("wheel_radius_m", vehicle.wheel_radius_m),
            ("semi_wheelbase_m", vehicle.semi_wheelbase_m),
            ("semi_bogie_spacing_m", vehicle.semi_bogie_spacing_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::BadVehicle { field, value });
            }
        }
        for (field, value) in [
            ("rail_mass_kg", track.rail_mass_kg),
            ("rail_stiffness_n_per_m", track.rail_stiffness_n_per_m),
            ("flange_stiffness_n_per_m", track.flange_stiffness_n_per_m),
            ("friction", track.friction),
            ("contact_semi_spacing_m", track.contact_semi_spacing_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::BadTrack { field, value });
            }
        }
        let mut mass = [0.0; N_DOF];
        mass[0] = vehicle.body.mass_kg;
        mass[1] = vehicle.body.izz_kg_m2;
        for b in 0..2 {
            let o = BLOCK_START[b];
            mass[o] = vehicle.bogie.mass_kg;
            mass[o + 1] = vehicle.bogie.izz_kg_m2;
            for k in 0..2 {
                let w = wheelset_dof(2 * b + k);
                mass[w] = vehicle.wheelset.mass_kg;
                mass[w + 1] = vehicle.wheelset.izz_kg_m2;
                mass[w + 2] = vehicle.wheelset.iyy_kg_m2;
                mass[rail_dof(2 * b + k, 0)] = track.rail_mass_kg;
                mass[rail_dof(2 * b + k, 1)] = track.rail_mass_kg;
            }
        }
        let xb = vehicle.semi_bogie_spacing_m;
        let a = vehicle.semi_wheelbase_m;
        // Quasi-static load transfer from the unbalanced lateral acceleration.
        let a_nc = v * v * curvature.abs() - GRAVITY * section.cant_mm * 1e-3 / CANT_BASE_M;
        let moment_per_accel = vehicle.body.mass_kg / 4.0 * vehicle.body_cg_height_m
            + vehicle.bogie.mass_kg / 2.0 * vehicle.bogie_cg_height_m
            + vehicle.wheelset.mass_kg * vehicle.wheel_radius_m;
        let dq = a_nc * moment_per_accel / (2.0 * track.contact_semi_spacing_m);
        let q0 = vehicle.static_wheel_load_n();
        // Outer wheel: left in a right-hand curve.
        let (q_left, q_right) = if curvature > 0.0 {
            (q0 + dq, q0 - dq)
        } else if curvature < 0.0 {
            (q0 - dq, q0 + dq)
        } else {
            (q0, q0)
        };
        let mut model = Self {
            tables,
            irregularity,
            track: *track,
            settings: *settings,
            shear_modulus_pa,
            perfect_track: false,
            speed_m_per_s: v,
            curvature_per_m: curvature,
            r0_m: vehicle.wheel_radius_m,
            inv_speed_s_per_m: 1.0 / v,
            inv_r0_per_m: 1.0 / vehicle.wheel_radius_m,
            omega0_per_s: v / vehicle.wheel_radius_m,
            mass,
            x_wheelset_m: [xb + a, xb - a, -xb + a, -xb - a],
            x_bogie_m: [xb, -xb],
            semi_wheelbase_m: a,
            wheel_load_n: [[q_left.max(0.0), q_right.max(0.0)]; 4],
            lateral_accel_m_per_s2: -curvature.signum() * a_nc,
            torque_nm: [torque_nm; 4],
            veh: vehicle.clone(),
            force: [0.0; N_DOF],
            k_blk: [[0.0; BLOCK * BLOCK]; 2],
            c_blk: [[0.0; BLOCK * BLOCK]; 2],
            k_const: [[0.0; BLOCK * BLOCK]; 2],
            c_const: [[0.0; BLOCK * BLOCK]; 2],
            lin: Linearization::default(),
            factors: [BlockFactor::default(); 2],
            factor_dt_s: 0.0,
            factor_contacts: 0,
            factor_age: 0,
            refreshes: 0,
            steady_steps: 0,
            static_body: false,
            potential_j: 0.0,
            power: EnergyLedger::default(),
            ledger: EnergyLedger::default(),
        };
        model.assemble_constant_jacobians();
        Ok(model)
    }

    pub fn speed_m_per_s(&self) -> f64 {
        self.speed_m_per_s
    }

    pub fn time_step_s(&self) -> f64 {
        self.settings.time_step_s
    }

    /// Steps from now on by `dt_s` (finite and positive, as the settings check it); the
    /// block Jacobians are made afresh at the first step after a change.
    pub(crate) fn set_time_step_s(&mut self, dt_s: f64) {
        self.settings.time_step_s = dt_s;
    }

    /// Quasi-static vertical wheel loads [side] (0 left, 1 right), N.
    pub fn wheel_loads_n(&self) -> [f64; 2] {
        self.wheel_load_n[0]
    }

    /// Work accumulated since the model was built (or since `reset_ledger`).
    pub fn ledger(&self) -> EnergyLedger {
        self.ledger
    }

    /// How many times the block Jacobians were assembled and factorised.
    pub fn jacobian_refreshes(&self) -> usize {
        self.refreshes
    }

    /// Pseudo-time steps the steady solves took since the model was built.
    pub fn steady_steps(&self) -> usize {
        self.steady_steps
    }

    pub fn reset_ledger(&mut self) {
        self.ledger = EnergyLedger::default();
    }

    /// A state with every body on its geometric curving position (zero suspension
    /// deflections, no creep): the start of a steady-state solve.
    pub fn geometric_state(&self) -> VehicleState {
        let mut st = VehicleState::default();
        // The body is a chord between its bogies: its centre lies k·X²/2 towards the
        // curve's centre; the bogie frames are chords between their wheelsets.
        let k = self.curvature_per_m;
        let xb = self.x_bogie_m[0];
        st.q[0] = k * xb * xb / 2.0;
        for b in 0..2 {
            let a = self.semi_wheelbase_m;
            st.q[bogie_dof(b)] = k * a * a / 2.0;
        }
        st
    }

    fn assemble_constant_jacobians(&mut self) {
        let p = &self.veh.primary;
        let s = &self.veh.secondary;
        let d = p.semi_spacing_m;
        let ds = s.semi_spacing_m;
        for b in 0..2 {
            let mut k = [0.0; BLOCK * BLOCK];
            let mut c = [0.0; BLOCK * BLOCK];
            for kk in 0..2 {
                let wl = 2 + 3 * kk;
                let xw = self.x_wheelset_m[2 * b + kk] - self.x_bogie_m[b];
                let gl = [(wl, 1.0), (0, -1.0), (1, -xw)];
                add_outer(&mut k, &gl, &gl, 2.0 * p.y.stiffness_n_per_m);
                add_outer(&mut c, &gl, &gl, 2.0 * p.y.damping_n_s_per_m);
                let gy = [(wl + 1, 1.0), (1, -1.0)];
                add_outer(&mut k, &gy, &gy, 2.0 * p.x.stiffness_n_per_m * d * d);
                add_outer(&mut c, &gy, &gy, 2.0 * p.x.damping_n_s_per_m * d * d);
                for side in 0..2 {
                    let r = 8 + 2 * kk + side;
                    k[r * BLOCK + r] += self.track.rail_stiffness_n_per_m;
                    c[r * BLOCK + r] += self.track.rail_damping_n_s_per_m;
                }
            }
            // The body side of the secondary is explicit; its bogie side is implicit.
            k[0] += 2.0 * s.y.stiffness_n_per_m;
            c[0] += 2.0 * s.y.damping_n_s_per_m;
            k[BLOCK + 1] += 2.0 * s.x.stiffness_n_per_m * ds * ds;
            c[BLOCK + 1] += 2.0 * s.x.damping_n_s_per_m * ds * ds;
            self.k_const[b] = k;
            self.c_const[b] = c;
        }
    }

    /// Adds the last evaluation's state-dependent Jacobians (bump stops, flanges, creep,
    /// gravitational stiffness) to the constant ones.
    #[inline(always)]
    fn assemble_jacobians(&mut self) {
        self.k_blk = self.k_const;
        self.c_blk = self.c_const;
        let lin = &self.lin;
        for b in 0..2 {
            self.k_blk[b][0] += lin.bump_n_per_m[b];
        }
        for w in 0..4 {
            let blk = w / 2;
            for side in 0..2 {
                if lin.flange_active & (1 << (2 * w + side)) != 0 {
                    let gl = &lin.flange[2 * w + side];
                    add_outer(
                        &mut self.k_blk[blk],
                        gl,
                        gl,
                        self.track.flange_stiffness_n_per_m,
                    );
                    add_outer(
                        &mut self.c_blk[blk],
                        gl,
                        gl,
                        self.track.flange_damping_n_s_per_m,
                    );
                }
            }
            for side in 0..2 {
                let t = &lin.tread[2 * w + side];
                let fm = [[t.f11, 0.0, 0.0], [0.0, t.f22, t.f23], [0.0, -t.f23, t.f33]];
                let cblk = &mut self.c_blk[blk];
                for (ri, row_i) in t.a_rows.iter().enumerate() {
                    for (rj, row_j) in t.a_rows.iter().enumerate() {
                        let fij = fm[ri][rj];
                        if fij == 0.0 {
                            continue;
                        }
                        for &(i, ai) in row_i {
                            for &(j, aj) in row_j {
                                cblk[i * BLOCK + j] += t.vel_sat * ai * fij * aj;
                            }
                        }
                    }
                }
                // ∂c0/∂q: ξ through the rolling radius (shift = y_w − mean rail), η
                // through ψ; φ has no positional part.
                let [r0, r1] = t.rails;
                let d_rows: [&[(usize, f64)]; 2] = [
                    &[
                        (t.wheelset, t.dxi_ds),
                        (r0, -0.5 * t.dxi_ds),
                        (r1, -0.5 * t.dxi_ds),
                    ],
                    &[(t.yaw, 1.0)],
                ];
                let kblk = &mut self.k_blk[blk];
                for (ri, row_i) in t.a_rows.iter().enumerate() {
                    for (rj, row_j) in d_rows.iter().enumerate() {
                        let fij = fm[ri][rj];
                        if fij == 0.0 {
                            continue;
                        }
                        for &(i, ai) in row_i {
                            for &(j, dj) in row_j.iter() {
                                kblk[i * BLOCK + j] += t.vel_sat * ai * fij * dj;
                            }
                        }
                    }
                }
                let gs = [(t.wheelset, 1.0), (t.rails[t.side], -1.0)];
                let gd = [(t.wheelset, 1.0), (r0, -0.5), (r1, -0.5)];
                add_outer(kblk, &gs, &gd, t.gravitational_n_per_m);
            }
        }
    }

    /// A linear spring–damper between DOFs: deflection g·q + g0, rate g·v + g0_rate.
    /// Adds its forces, returns (deflection, rate).
    #[inline(always)]
    fn spring<const LEDGER: bool>(
        &mut self,
        st: &VehicleState,
        g: &[(usize, f64)],
        g0: f64,
        k: f64,
        c: f64,
    ) -> (f64, f64) {
        let mut d = g0;
        let mut r = 0.0;
        for &(i, gi) in g {
            d += gi * st.q[i];
            r += gi * st.v[i];
        }
        let f = k * d + c * r;
        for &(i, gi) in g {
            self.force[i] -= gi * f;
        }
        if LEDGER {
            self.potential_j += 0.5 * k * d * d;
            self.power.damping_j += c * r * r;
        }
        (d, r)
    }

    /// Evaluates all forces at `st` (vehicle at `s_m` along the section) into the scratch,
    /// assembles the block Jacobians and fills `out` (`RECORD` and `LEDGER` as in
    /// [`Self::step_with`]).
    #[inline(always)] // into the processor-specific clones of a section run
    fn evaluate<const RECORD: bool, const LEDGER: bool>(
        &mut self,
        st: &VehicleState,
        s_m: f64,
        out: &mut StepContacts,
        linearize: bool,
    ) {
        self.force = [0.0; N_DOF];
        self.lin.bump_n_per_m = [0.0; 2];
        self.lin.flange_active = 0;
        self.potential_j = 0.0;
        self.power = EnergyLedger::default();
        let kappa = self.curvature_per_m;
        let p = self.veh.primary;
        let sec = self.veh.secondary;

        // Quasi-static lateral forces on the bodies (not on the track).
        let ay = self.lateral_accel_m_per_s2;
        for i in LATERAL_BODY_DOFS {
            let f = self.mass[i] * ay;
            self.force[i] += f;
            if LEDGER {
                self.power.lateral_j += f * st.v[i];
            }
        }

        // Secondary suspension: body explicit, bogie side in the block.
        for b in 0..2 {
            let xb = self.x_bogie_m[b];
            let ib = bogie_dof(b);
            let gl = [(ib, 1.0), (0, -1.0), (1, -xb)];
            let (d, _) = self.spring::<LEDGER>(
                st,
                &gl,
                kappa * xb * xb / 2.0,
                2.0 * sec.y.stiffness_n_per_m,
                2.0 * sec.y.damping_n_s_per_m,
            );
            // Bump stop (per side, both sides act together laterally).
            let over = d.abs() - sec.bump_stop_clearance_m;
            if over > 0.0 {
                let kb = 2.0 * sec.bump_stop_stiffness_n_per_m;
                let f = kb * over * d.signum();
                for &(i, gi) in &gl {
                    self.force[i] -= gi * f;
                }
                if LEDGER {
                    self.potential_j += 0.5 * kb * over * over;
                }
                self.lin.bump_n_per_m[b] = kb;
            }
            let ds = sec.semi_spacing_m;
            self.spring::<LEDGER>(
                st,
                &[(ib + 1, 1.0), (1, -1.0)],
                kappa * xb,
                2.0 * sec.x.stiffness_n_per_m * ds * ds,
                2.0 * sec.x.damping_n_s_per_m * ds * ds,
            );
        }

        // Primary suspension.
        let d = p.semi_spacing_m;
        for w in 0..4 {
            let b = w / 2;
            let ib = bogie_dof(b);
            let iw = wheelset_dof(w);
            let xw = self.x_wheelset_m[w] - self.x_bogie_m[b];
            self.spring::<LEDGER>(
                st,
                &[(iw, 1.0), (ib, -1.0), (ib + 1, -xw)],
                kappa * xw * xw / 2.0,
                2.0 * p.y.stiffness_n_per_m,
                2.0 * p.y.damping_n_s_per_m,
            );
            self.spring::<LEDGER>(
                st,
                &[(iw + 1, 1.0), (ib + 1, -1.0)],
                kappa * xw,
                2.0 * p.x.stiffness_n_per_m * d * d,
                2.0 * p.x.damping_n_s_per_m * d * d,
            );
            for side in 0..2 {
                let ir = rail_dof(w, side);
                self.spring::<LEDGER>(
                    st,
                    &[(ir, 1.0)],
                    0.0,
                    self.track.rail_stiffness_n_per_m,
                    self.track.rail_damping_n_s_per_m,
                );
            }
        }
        // The springs' Jacobians are the constant matrices.

        // Wheel–rail contact and torques.
        for w in 0..4 {
            self.wheelset_contact::<RECORD, LEDGER>(st, s_m, w, out, linearize);
        }
    }

    #[inline(always)] // into the processor-specific clones of a section run
    fn wheelset_contact<const RECORD: bool, const LEDGER: bool>(
        &mut self,
        st: &VehicleState,
        s_m: f64,
        w: usize,
        out: &mut StepContacts,
        linearize: bool,
    ) {
        let vel = self.speed_m_per_s;
        let kappa = self.curvature_per_m;
        let r0 = self.r0_m;
        let omega0 = self.omega0_per_s;
        let bsp = self.track.contact_semi_spacing_m;
        let mu = self.track.friction;
        let blk = w / 2;
        let off = BLOCK_START[blk];
        let iy = wheelset_dof(w);
        let ipsi = iy + 1;
        let irot = iy + 2;
        let ir = [rail_dof(w, 0), rail_dof(w, 1)];
        let [(irr_l, dirr_l), (irr_r, dirr_r)] = if self.perfect_track {
            [(0.0, 0.0); 2]
        } else {
            self.irregularity.at(s_m + self.x_wheelset_m[w])
        };
        let u = [irr_l + st.q[ir[0]], irr_r + st.q[ir[1]]];
        let du = [dirr_l, dirr_r];
        let um = 0.5 * (u[0] + u[1]);
        let shift_m = st.q[iy] - um;
        let shift_mm = shift_m * 1e3;
        // The one or two samples around the shift (solved now where first read) give the
        // contacts, the interval's slopes and the tread trigonometry.
        let at = self.tables[w].at(shift_mm);
        let treads = at.treads();
        let gaps_mm = at.flange_gaps_mm();
        let slopes = at.slopes();
        out.shift_m[w] = shift_m;
        out.yaw_rad[w] = st.q[ipsi];
        let psi = st.q[ipsi];
        let psi_dot = st.v[ipsi];
        let omega = st.v[irot];
        let loc = |i: usize| i - off;

        // Torque.
        self.force[irot] += self.torque_nm[w];
        if LEDGER {
            self.power.torque_j += self.torque_nm[w] * (omega0 + omega);
        }

        let mut q_treads = [0.0; 2];
        for side in 0..2 {
            // Side sign: −1 left, +1 right (lateral position of the wheel, y to the right).
            let sg = if side == 0 { -1.0 } else { 1.0 };
            let q_static = self.wheel_load_n[w][side];

            // Flange connection. Penetration −gap: the table's gap at the mean shift,
            // corrected for this rail's offset from the mean.
            let gap_slope = slopes.gap[side];
            let gap_m = gaps_mm[side] * 1e-3 + if side == 1 { u[1] - um } else { um - u[0] };
            // d(pen)/d(shift) = −gap slope; rails enter through the shift (−½ each) and
            // the offset, which is (u_r − u_l)/2 on both sides (a widening gauge opens
            // both gaps), so both sides share one pair of rail coefficients.
            let ds_coef = -gap_slope;
            let (cl, cr) = (-0.5 * ds_coef + 0.5, -0.5 * ds_coef - 0.5);
            let g_pen = [(iy, ds_coef), (ir[0], cl), (ir[1], cr)];
            let mut fo = FlangeOutput::default();
            let mut flange_vertical_n = 0.0;
            let pen = -gap_m;
            let mut rate = vel * (cl * du[0] + cr * du[1]);
            for &(i, gi) in &g_pen {
                rate += gi * st.v[i];
            }
            // Engaged while the rigid profiles overlap; the implicit solve then carries
            // the connection's stiffness and damping to the step's end.
            if pen > 0.0 {
                let f_lat = self.track.flange_stiffness_n_per_m * pen
                    + self.track.flange_damping_n_s_per_m * rate;
                let mut dof_rate = 0.0;
                for &(i, gi) in &g_pen {
                    self.force[i] -= gi * f_lat;
                    dof_rate += gi * st.v[i];
                }
                if LEDGER {
                    self.power.lateral_j -= f_lat * dof_rate;
                }
                self.lin.flange_active |= 1 << (2 * w + side);
                self.lin.flange[2 * w + side] =
                    [(loc(iy), ds_coef), (loc(ir[0]), cl), (loc(ir[1]), cr)];
                // Friction and wear follow the compressive part of the force.
                let f_lat = f_lat.max(0.0);
                if f_lat > 0.0 {
                    let fc = at.flange(side);
                    let delta_f = fc.contact_angle_rad.abs().max(0.1);
                    let normal = f_lat / delta_f.sin();
                    flange_vertical_n = normal * delta_f.cos();
                    // Flange sliding: longitudinal from the radius difference and yaw
                    // rate, transverse ≈ V·ψ (flange rubbing).
                    let r_f = fc.rolling_radius_mm * 1e-3;
                    let vx0 = vel * (-(r_f - r0) / r0 - sg * bsp * kappa);
                    let vx = vx0 - sg * bsp * psi_dot - r_f * omega;
                    let vt = vel * psi;
                    let eps = self.settings.flange_slip_regularisation_m_per_s;
                    let vabs = (vx * vx + vt * vt + eps * eps).sqrt();
                    let ff = mu * normal;
                    let ff_per_v = ff / vabs;
                    let fx = -ff_per_v * vx;
                    let ft = -ff_per_v * vt;
                    self.force[ipsi] += -sg * bsp * fx;
                    self.force[irot] += -r_f * fx;
                    let p_fric = -(fx * vx + ft * vt);
                    if LEDGER {
                        self.power.friction_j += p_fric;
                        // The nominal-spin share Ω0·(contact torque) is booked after
                        // the implicit solve, from the torque the step really applied.
                        self.power.drawbar_j += -(fx * vx0 + ft * vt);
                    }
                    let cbrt = fast_cbrt(normal);
                    fo = FlangeOutput {
                        active: true,
                        contact: fc,
                        lateral_n: f_lat,
                        normal_n: normal,
                        a_m: fc.a_mm_per_cbrt_n * cbrt * 1e-3,
                        b_m: fc.b_mm_per_cbrt_n * cbrt * 1e-3,
                        friction_n: ff,
                        sliding_m_per_s: (vx * vx + vt * vt).sqrt(),
                        power_w: p_fric,
                    };
                }
            }
            if RECORD {
                out.flange[2 * w + side] = fo;
            } else {
                let o = &mut out.flange[2 * w + side];
                o.active = fo.active;
                o.power_w = fo.power_w;
            }
            q_treads[side] =
                (q_static - flange_vertical_n).max(self.settings.min_tread_load_share * q_static);
        }
        // The tread patch geometry of both wheels side by side: two independent chains of
        // trigonometry, division and cube root that the processor overlaps.
        let (sd2, cd2) = (
            at.tread_sin_cos(0, treads[0].contact_angle_rad),
            at.tread_sin_cos(1, treads[1].contact_angle_rad),
        );
        let sin_cos = [sd2, cd2];
        let normals = [q_treads[0] / sin_cos[0].1, q_treads[1] / sin_cos[1].1];
        let cbrts = [fast_cbrt(normals[0]), fast_cbrt(normals[1])];
        // Divisions by V and r0 as products with their inverses (hot path).
        let inv_vel = self.inv_speed_s_per_m;
        let inv_r0 = self.inv_r0_per_m;
        for side in 0..2 {
            let sg = if side == 0 { -1.0 } else { 1.0 };
            // Tread contact.
            let tc = treads[side];
            let q_tread = q_treads[side];
            let (sd, cd) = sin_cos[side];
            let normal = normals[side];
            let cbrt = cbrts[side];
            let a_m = tc.a_mm_per_cbrt_n * cbrt * 1e-3;
            let b_m = tc.b_mm_per_cbrt_n * cbrt * 1e-3;
            let r = tc.rolling_radius_mm * 1e-3;
            // Creepages in Kalker's axes for this wheel (x forward, y to the left, z up),
            // split into c0 (state positions, irregularity, curve) + A·v.
            // ξ = (V_centre − Ω·r)/V with V_centre = V − p·(ψ̇ + V·k), p = sg·b.
            let c0 = [
                -(r - r0) * inv_r0 - sg * bsp * kappa,
                psi + du[side],
                -sg * sd * inv_r0 - kappa * cd,
            ];
            // Rows ξ, η, φ; columns (local DOFs) y_w, ψ_w, θ, rail.
            let a_rows: [[(usize, f64); 2]; 3] = [
                [(ipsi, -sg * bsp * inv_vel), (irot, -r * inv_vel)],
                [(iy, -inv_vel), (ir[side], inv_vel)],
                [(ipsi, -cd * inv_vel), (irot, -sg * sd * inv_vel)],
            ];
            let mut cr = c0;
            for (row, c) in a_rows.iter().zip(cr.iter_mut()) {
                for &(i, ai) in row {
                    *c += ai * st.v[i];
                }
            }
            let input = CreepInput {
                normal_n: normal,
                a_m,
                b_m,
                shear_modulus_pa: self.shear_modulus_pa,
                coeffs: KalkerCoefficients {
                    c11: tc.c11,
                    c22: tc.c22,
                    c23: tc.c23,
                    c33: tc.c33,
                },
                xi: cr[0],
                eta: cr[1],
                phi_per_m: cr[2],
                friction: mu,
            };
            let cf = creep_forces(&input);
            let fvec = [cf.fx_n, cf.fy_n, cf.mz_nm];
            for (row, f) in a_rows.iter().zip(fvec) {
                for &(i, ai) in row {
                    self.force[i] += vel * ai * f;
                }
            }
            if LEDGER {
                let p_fric = -vel * (fvec[0] * cr[0] + fvec[1] * cr[1] + fvec[2] * cr[2]);
                let carrier = -vel * (fvec[0] * c0[0] + fvec[1] * c0[1] + fvec[2] * c0[2]);
                self.power.friction_j += p_fric;
                self.power.drawbar_j += carrier;
            }

            // Linearised creep (assembled on refresh): C = V·sat·Aᵀ·Fm·A, K from the
            // positional creepages, and the gravitational stiffness.
            if linearize {
                let g = self.shear_modulus_pa;
                let ab = a_m * b_m;
                let sab = ab.sqrt();
                let local =
                    |row: [(usize, f64); 2]| [(loc(row[0].0), row[0].1), (loc(row[1].0), row[1].1)];
                self.lin.tread[2 * w + side] = TreadLinearization {
                    a_rows: [local(a_rows[0]), local(a_rows[1]), local(a_rows[2])],
                    vel_sat: vel * cf.saturation,
                    f11: g * ab * tc.c11,
                    f22: g * ab * tc.c22,
                    f23: g * ab * sab * tc.c23,
                    f33: g * ab * ab * tc.c33,
                    dxi_ds: -slopes.radius[side] * inv_r0,
                    gravitational_n_per_m: sg * q_tread * slopes.tan_angle_per_mm[side] * 1e3,
                    wheelset: loc(iy),
                    yaw: loc(ipsi),
                    rails: [loc(ir[0]), loc(ir[1])],
                    side,
                };
            }
            // Lateral component of the normal force: +N·sin δ on the left wheel,
            // −N·sin δ on the right (towards the track centre), reaction on the rail.
            let f_n = -sg * normal * sd;
            self.force[iy] += f_n;
            self.force[ir[side]] -= f_n;
            if LEDGER {
                self.power.lateral_j += f_n * (st.v[iy] - st.v[ir[side]]);
            }

            let power_w = -vel * (fvec[0] * cr[0] + fvec[1] * cr[1]);
            if !RECORD {
                out.tread[2 * w + side].power_w = power_w;
                continue;
            }
            out.tread[2 * w + side] = TreadOutput {
                contact: tc,
                normal_n: normal,
                a_m,
                b_m,
                fx_n: fvec[0],
                fy_n: fvec[1],
                mz_nm: fvec[2],
                xi: cr[0],
                eta: cr[1],
                phi_per_m: cr[2],
                power_w,
            };
        }
    }

    /// Kinetic energy (spin about V/r0 included) plus the potential of the last
    /// evaluation, J.
    fn mechanical_energy(&self, st: &VehicleState) -> f64 {
        let omega0 = self.omega0_per_s;
        let mut e = self.potential_j;
        for i in 0..N_DOF {
            let v = if is_spin_dof(i) {
                omega0 + st.v[i]
            } else {
                st.v[i]
            };
            e += 0.5 * self.mass[i] * v * v;
        }
        e
    }

    /// Advances `st` by one time step from position `s_m` along the section; the contact
    /// results at the start of the step land in `out`.
    #[inline(always)] // into the processor-specific clones of a section run
    pub fn step(&mut self, st: &mut VehicleState, s_m: f64, out: &mut StepContacts) {
        self.step_with::<true, true>(st, s_m, out);
    }

    /// [`Self::step`] with two records made optional, neither of which feeds back into
    /// the motion. With `RECORD` false only what a run sums at every step is filled in
    /// `out` (shifts, yaws, the contacts' frictional powers and which flanges are
    /// engaged), the rest left as it was: the wear laws read the contacts only at their
    /// sampled steps (`SectionRunSettings::wear_sample_steps`), and the full record is
    /// ≈ 3 kB of stores per step. With `LEDGER` false the energy ledger
    /// ([`Self::ledger`]) is not kept: the powers it integrates are the model's check
    /// (the energy-balance test of the section runs), not an input of the wear.
    #[inline(always)] // into the processor-specific clones of a section run
    pub fn step_with<const RECORD: bool, const LEDGER: bool>(
        &mut self,
        st: &mut VehicleState,
        s_m: f64,
        out: &mut StepContacts,
    ) {
        let dt = self.settings.time_step_s;
        // The tread linearisation is made only for a refresh: one is due by age or step
        // length before the evaluation, or by a change of the contact set it finds (rare:
        // then the evaluation is repeated, to the same bits, with the linearisation).
        let aged = !(self.factor_dt_s == dt
            && (self.factor_age as f64) * dt < self.settings.jacobian_refresh_s - 0.5 * dt);
        self.evaluate::<RECORD, LEDGER>(st, s_m, out, aged);
        let contacts = self.lin.contact_set();
        let refresh = aged || self.factor_contacts != contacts;
        if refresh {
            if !aged {
                self.evaluate::<RECORD, LEDGER>(st, s_m, out, true);
            }
            self.assemble_jacobians();
            for (b, &o) in BLOCK_START.iter().enumerate() {
                self.factors[b].factor(&self.k_blk[b], &self.c_blk[b], block_of(&self.mass, o), dt);
            }
            self.factor_dt_s = dt;
            self.factor_contacts = contacts;
            self.factor_age = 0;
            self.refreshes += 1;
        }
        self.factor_age += 1;
        let v_old = st.v;
        let factors = &self.factors;
        for (b, &o) in BLOCK_START.iter().enumerate() {
            let dv = factors[b].solve(
                &self.k_blk[b],
                block_of(&self.force, o),
                block_of(&st.v, o),
                dt,
            );
            for (i, dv) in dv.iter().enumerate() {
                st.v[o + i] += dv;
                st.q[o + i] += dt * st.v[o + i];
            }
        }
        if self.static_body {
            self.settle_body(st);
        } else {
            for i in 0..2 {
                st.v[i] += dt * self.force[i] / self.mass[i];
                st.q[i] += dt * st.v[i];
            }
        }
        if !LEDGER {
            return;
        }
        // Work of the contact torques on the nominal spin Ω0, from the spin change the
        // step applied: I·Δω = (T + Q_contact)·dt.
        let omega0 = self.omega0_per_s;
        for w in 0..4 {
            let i = wheelset_dof(w) + 2;
            let q_contact_dt = self.mass[i] * (st.v[i] - v_old[i]) - self.torque_nm[w] * dt;
            self.ledger.drawbar_j += omega0 * q_contact_dt;
        }
        // Powers at the step's start (first order in dt, like the scheme).
        let p = self.power;
        self.ledger.friction_j += p.friction_j * dt;
        self.ledger.torque_j += p.torque_j * dt;
        self.ledger.drawbar_j += p.drawbar_j * dt;
        self.ledger.lateral_j += p.lateral_j * dt;
        self.ledger.damping_j += p.damping_j * dt;
    }

    /// Puts the body on its static equilibrium on the bogie frames of `st` (the step's
    /// end) and stops it: Newton's method on its lateral and yaw balance, the unbalanced
    /// lateral force against the secondary springs and bump stops. The bump stops make
    /// the balance piecewise linear and convex in each deflection, so the iteration lands
    /// on the stops' branch and ends there in a few steps.
    fn settle_body(&self, st: &mut VehicleState) {
        let sec = self.veh.secondary;
        let k_lat = 2.0 * sec.y.stiffness_n_per_m;
        let k_bump = 2.0 * sec.bump_stop_stiffness_n_per_m;
        let k_yaw = 2.0 * sec.x.stiffness_n_per_m * sec.semi_spacing_m * sec.semi_spacing_m;
        let kappa = self.curvature_per_m;
        let lateral_n = self.mass[0] * self.lateral_accel_m_per_s2;
        for _ in 0..16 {
            let mut r = [lateral_n, 0.0];
            let mut k = [[0.0; 2]; 2];
            for b in 0..2 {
                let xb = self.x_bogie_m[b];
                let ib = bogie_dof(b);
                let d = kappa * xb * xb / 2.0 + st.q[ib] - st.q[0] - xb * st.q[1];
                let over = d.abs() - sec.bump_stop_clearance_m;
                let (f, kd) = if over > 0.0 {
                    (k_lat * d + k_bump * over * d.signum(), k_lat + k_bump)
                } else {
                    (k_lat * d, k_lat)
                };
                let d_yaw = kappa * xb + st.q[ib + 1] - st.q[1];
                r[0] += f;
                r[1] += xb * f + k_yaw * d_yaw;
                k[0][0] += kd;
                k[0][1] += kd * xb;
                k[1][1] += kd * xb * xb + k_yaw;
            }
            let det = k[0][0] * k[1][1] - k[0][1] * k[0][1];
            let dq = [
                (k[1][1] * r[0] - k[0][1] * r[1]) / det,
                (k[0][0] * r[1] - k[0][1] * r[0]) / det,
            ];
            st.q[0] += dq[0];
            st.q[1] += dq[1];
            if dq[0].abs().max(dq[1].abs()) < 1e-13 {
                break;
            }
        }
        st.v[0] = 0.0;
        st.v[1] = 0.0;
    }

    /// Mechanical energy of a state, J (kinetic with the nominal spin, suspension and
    /// rail springs; the flange connection counts among the lateral forces).
    pub fn energy_of(&mut self, st: &VehicleState, s_m: f64) -> f64 {
        let mut scratch = StepContacts::default();
        self.evaluate::<false, true>(st, s_m, &mut scratch, false);
        self.mechanical_energy(st)
    }

    /// Quasi-static curving: integrates on perfect track with a large implicit step from
    /// `start` (or the geometric curving position) until no lateral or yaw coordinate
    /// moves by more than 1e-9 (m or rad) in a step. Returns the settled state
    /// (velocities zeroed except the spin).
    ///
    /// Only the equilibrium counts, not the way there: the body, explicit in the
    /// dynamics, would settle by its own damping in ≈ 5 s of pseudo-time (≈ 540 steps);
    /// it is put on its static equilibrium every step instead. A solve whose largest change
    /// has not halved in 200 steps (a contact chattering between two sets) ends with its
    /// last state: it only starts the transient. The step stays 10 ms: longer ones turn
    /// the implicit step into Newton's method on the saturated longitudinal creep, which
    /// can spin a flanging wheelset up to thousands of rad/s (measured with a step growing
    /// ×1.5 to 0.1 s: a R 600 m run then wore 1000× its load).
    #[inline(always)]
    pub fn steady_state(
        &mut self,
        start: Option<&VehicleState>,
    ) -> Result<VehicleState, DynamicsError> {
        // 10 ms: four times the accuracy step, still ω·dt < 0.3 on the kinematic mode.
        const STEP_S: f64 = 10e-3;
        const SETTLED: f64 = 1e-9;
        const MAX_STEPS: usize = 4000;
        let saved_dt = self.settings.time_step_s;
        let saved_ledger = self.ledger;
        self.perfect_track = true;
        self.static_body = true;
        let mut st = start.cloned().unwrap_or_else(|| self.geometric_state());
        let mut out = StepContacts::default();
        let mut s = 0.0;
        let mut result = Ok(());
        self.settings.time_step_s = STEP_S;
        let mut progress = Progress::default();
        for _ in 0..MAX_STEPS {
            let before = st.q;
            self.step_with::<false, false>(&mut st, s, &mut out);
            self.steady_steps += 1;
            s += self.speed_m_per_s * STEP_S;
            if !st.q.iter().chain(st.v.iter()).all(|x| x.is_finite()) {
                result = Err(DynamicsError::Diverged(s));
                break;
            }
            let change = (0..N_DOF)
                .filter(|i| !is_spin_dof(*i))
                .map(|i| (st.q[i] - before[i]).abs())
                .fold(0.0, f64::max);
            if change < SETTLED || progress.stalled(change) {
                break;
            }
        }
        self.settings.time_step_s = saved_dt;
        self.perfect_track = false;
        self.static_body = false;
        self.ledger = saved_ledger;
        result?;
        for i in 0..N_DOF {
            if !is_spin_dof(i) {
                st.v[i] = 0.0;
            }
        }
        Ok(st)
    }
}

/// Whether an iteration still converges: it has stalled once its change per step has
/// not halved for `STALL_STEPS` steps.
#[derive(Default)]
struct Progress {
    best: Option<f64>,
    since_best: usize,
}

impl Progress {
    const STALL_STEPS: usize = 200;

    /// Books one step's change; true once the iteration has stalled.
    fn stalled(&mut self, change: f64) -> bool {
        // A NaN change is no progress.
        if self.best.is_none_or(|best| change < 0.5 * best) {
            self.best = Some(change);
            self.since_best = 0;
            false
        } else {
            self.since_best += 1;
            self.since_best >= Self::STALL_STEPS
        }
    }
}

/// Lateral DOFs of the bodies (body, bogie frames, wheelsets), which carry the
/// quasi-static lateral force.
const LATERAL_BODY_DOFS: [usize; 7] = [0, 2, 4, 7, 14, 16, 19];
/// Spin-rotation DOFs of the wheelsets.
const SPIN_DOFS: [usize; 4] = [6, 9, 18, 21];

#[inline]
fn is_spin_dof(i: usize) -> bool {
    SPIN_DOFS.contains(&i)
}

/// The BLOCK entries of a bogie block starting at global DOF `o`.
#[inline]
fn block_of(x: &[f64; N_DOF], o: usize) -> &[f64; BLOCK] {
    x[o..o + BLOCK]
        .try_into()
        .unwrap_or_else(|_| unreachable!("bogie blocks lie inside the state"))
}

/// Local indices (within a bogie block) of wheelset group g: the wheelset's lateral, yaw
/// and spin DOFs, then its left and right rail masses. The frame is local 0 and 1.
const GROUP: [[usize; 5]; 2] = [[2, 3, 4, 8, 9], [5, 6, 7, 10, 11]];

/// One bogie block's iteration matrix A = M + dt·C + dt²·K, factorised for the linearly
/// implicit Euler step A·Δv = dt·(F − dt·K·v).
///
/// The block is an arrowhead: the two wheelset groups (wheelset + its two rail masses,
/// 5 DOF each) couple to the frame (2 DOF) through the primary suspension but never to
/// each other (`bogie_block_couples_its_wheelset_groups_only_through_the_frame` checks
/// this). Eliminating each group onto the frame (Schur complement) costs two 5×5
/// factorisations and a 2×2 inverse instead of a dense 12×12 elimination, with the same
/// result to rounding; a solve with the factors is then a few substitutions.
#[derive(Clone, Copy, Default)]
struct BlockFactor {
    groups: [Lu5; 2],
    /// A_gg⁻¹·A_gf: each group's response to the frame's two DOFs.
    group_to_frame: [[[f64; 2]; 5]; 2],
    /// A_fg: the frame rows of each group's columns.
    frame_rows: [[[f64; 5]; 2]; 2],
    /// Inverse of the frame's Schur complement S = A_ff − Σ_g A_fg·A_gg⁻¹·A_gf.
    schur_inv: [[f64; 2]; 2],
}

#[allow(clippy::needless_range_loop)] // row/column indices read as the algebra does
impl BlockFactor {
    /// Factorises A in place (the step is called every time step: no moves of the
    /// factors).
    #[inline(always)]
    fn factor(
        &mut self,
        k: &[f64; BLOCK * BLOCK],
        c: &[f64; BLOCK * BLOCK],
        mass: &[f64; BLOCK],
        dt: f64,
    ) {
        let dt2 = dt * dt;
        let a = |i: usize, j: usize| {
            let x = dt * c[i * BLOCK + j] + dt2 * k[i * BLOCK + j];
            if i == j { x + mass[i] } else { x }
        };
        let mut s = [[a(0, 0), a(0, 1)], [a(1, 0), a(1, 1)]];
        for (g, idx) in GROUP.iter().enumerate() {
            let lu = &mut self.groups[g];
            for r in 0..5 {
                for cc in 0..5 {
                    lu.m[r][cc] = a(idx[r], idx[cc]);
                }
            }
            lu.factor();
            let mut x0 = [0.0; 5];
            let mut x1 = [0.0; 5];
            for r in 0..5 {
                x0[r] = a(idx[r], 0);
                x1[r] = a(idx[r], 1);
            }
            lu.solve(&mut x0);
            lu.solve(&mut x1);
            for r in 0..5 {
                self.group_to_frame[g][r] = [x0[r], x1[r]];
            }
            for fi in 0..2 {
                for r in 0..5 {
                    let afg = a(fi, idx[r]);
                    self.frame_rows[g][fi][r] = afg;
                    s[fi][0] -= afg * x0[r];
                    s[fi][1] -= afg * x1[r];
                }
            }
        }
        let inv_det = 1.0 / (s[0][0] * s[1][1] - s[0][1] * s[1][0]);
        self.schur_inv = [
            [s[1][1] * inv_det, -s[0][1] * inv_det],
            [-s[1][0] * inv_det, s[0][0] * inv_det],
        ];
    }

    /// Δv of one step with these factors; `k` is the stiffness they were made from.
    #[inline(always)]
    fn solve(
        &self,
        k: &[f64; BLOCK * BLOCK],
        force: &[f64; BLOCK],
        v: &[f64; BLOCK],
        dt: f64,
    ) -> [f64; BLOCK] {
        let mut rhs = [0.0; BLOCK];
        for (i, r) in rhs.iter_mut().enumerate() {
            let row = &k[i * BLOCK..(i + 1) * BLOCK];
            let kv: f64 = row.iter().zip(v).map(|(kij, vj)| kij * vj).sum();
            *r = dt * (force[i] - dt * kv);
        }
        let mut rf = [rhs[0], rhs[1]];
        let mut z = [[0.0; 5]; 2];
        for (g, idx) in GROUP.iter().enumerate() {
            for r in 0..5 {
                z[g][r] = rhs[idx[r]];
            }
            self.groups[g].solve(&mut z[g]);
            for fi in 0..2 {
                for r in 0..5 {
                    rf[fi] -= self.frame_rows[g][fi][r] * z[g][r];
                }
            }
        }
        let si = &self.schur_inv;
        let xf = [
            si[0][0] * rf[0] + si[0][1] * rf[1],
            si[1][0] * rf[0] + si[1][1] * rf[1],
        ];
        let mut out = [0.0; BLOCK];
        out[0] = xf[0];
        out[1] = xf[1];
        for (g, idx) in GROUP.iter().enumerate() {
            for r in 0..5 {
                let y = &self.group_to_frame[g][r];
                out[idx[r]] = z[g][r] - y[0] * xf[0] - y[1] * xf[1];
            }
        }
        out
    }
}

/// Solves one bogie block's linearly implicit Euler step
/// (M + dt·C + dt²·K)·Δv = dt·(F − dt·K·v) for Δv (a fresh factorisation).
#[cfg(test)]
fn solve_block(
    k: &[f64; BLOCK * BLOCK],
    c: &[f64; BLOCK * BLOCK],
    mass: &[f64; BLOCK],
    force: &[f64; BLOCK],
    v: &[f64; BLOCK],
    dt: f64,
) -> [f64; BLOCK] {
    let mut f = BlockFactor::default();
    f.factor(k, c, mass, dt);
    f.solve(k, force, v, dt)
}

/// LU factors of a 5×5 matrix with partial pivoting: L's multipliers below the
/// diagonal, U above it, the inverse pivots, and the row swap made at each column.
#[derive(Clone, Copy, Default)]
struct Lu5 {
    m: [[f64; 5]; 5],
    inv_pivot: [f64; 5],
    swap: [usize; 5],
}

impl Lu5 {
    #[allow(clippy::needless_range_loop)] // row/column indices read as the algebra does
    #[inline(always)]
    fn factor(&mut self) {
        let Self { m, inv_pivot, swap } = self;
        for col in 0..5 {
            let mut piv = col;
            let mut best = m[col][col].abs();
            for r in col + 1..5 {
                let v = m[r][col].abs();
                if v > best {
                    best = v;
                    piv = r;
                }
            }
            m.swap(col, piv);
            swap[col] = piv;
            let d = 1.0 / m[col][col];
            inv_pivot[col] = d;
            for r in col + 1..5 {
                let f = m[r][col] * d;
                m[r][col] = f;
                for j in col + 1..5 {
                    m[r][j] -= f * m[col][j];
                }
            }
        }
    }

    /// Solves in place: `x` holds the right-hand side on entry.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn solve(&self, x: &mut [f64; 5]) {
        // The factor swapped whole rows, multipliers included: permute first.
        for col in 0..5 {
            x.swap(col, self.swap[col]);
        }
        for col in 0..5 {
            for r in col + 1..5 {
                x[r] -= self.m[r][col] * x[col];
            }
        }
        for col in (0..5).rev() {
            let mut s = x[col];
            for j in col + 1..5 {
                s -= self.m[col][j] * x[j];
            }
            x[col] = s * self.inv_pivot[col];
        }
    }
}

/// Gaussian elimination with partial pivoting on a dense BLOCK×BLOCK system: the
/// reference the structured [`solve_block`] is tested against.
#[cfg(test)]
fn solve_in_place(m: &mut [f64; BLOCK * BLOCK], b: &mut [f64; BLOCK]) {
    for col in 0..BLOCK {
        let mut piv = col;
        let mut best = m[col * BLOCK + col].abs();
        for r in col + 1..BLOCK {
            let v = m[r * BLOCK + col].abs();
            if v > best {
                best = v;
                piv = r;
            }
        }
        if piv != col {
            for j in 0..BLOCK {
                m.swap(col * BLOCK + j, piv * BLOCK + j);
            }
            b.swap(col, piv);
        }
        let d = m[col * BLOCK + col];
        for r in col + 1..BLOCK {
            let f = m[r * BLOCK + col] / d;
            if f == 0.0 {
                continue;
            }
            for j in col..BLOCK {
                m[r * BLOCK + j] -= f * m[col * BLOCK + j];
            }
            b[r] -= f * b[col];
        }
    }
    for col in (0..BLOCK).rev() {
        let mut s = b[col];
        for j in col + 1..BLOCK {
            s -= m[col * BLOCK + j] * b[j];
        }
        b[col] = s / m[col * BLOCK + col];
    }
}

/// Test fixtures: an analytic coned wheelset (cone 0.05 on the tread, flange clearance
/// closing at ±7 mm) — a real geometry, used until profile tables are needed.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::contact::table::{
        FlangeContact, WheelContact, WheelsetContactState, WheelsetContactTable,
    };

    fn wheel(y_mm: f64, cone: f64) -> WheelContact {
        WheelContact {
            wheel_y_mm: y_mm,
            rail_y_mm: 0.3 * y_mm,
            rolling_radius_mm: 460.0 - cone * y_mm,
            contact_angle_rad: cone,
            wheel_curvature_per_mm: 0.0,
            rail_curvature_per_mm: 1.0 / 300.0,
            a_mm_per_cbrt_n: 0.16,
            b_mm_per_cbrt_n: 0.13,
            band_offset_mm: 0.0,
            c11: 4.3,
            c22: 3.9,
            c23: 1.6,
            c33: 1.2,
        }
    }

    fn flange(gap_mm: f64) -> FlangeContact {
        FlangeContact {
            gap_mm,
            contact: WheelContact {
                wheel_y_mm: -35.0,
                rail_y_mm: -33.0,
                rolling_radius_mm: 476.0,
                contact_angle_rad: 1.2,
                wheel_curvature_per_mm: -1.0 / 20.0,
                rail_curvature_per_mm: 1.0 / 13.0,
                a_mm_per_cbrt_n: 0.11,
                b_mm_per_cbrt_n: 0.06,
                band_offset_mm: 0.0,
                c11: 4.8,
                c22: 4.4,
                c23: 2.0,
                c33: 1.5,
            },
        }
    }

    pub(crate) fn coned_table(cone: f64) -> WheelsetContactTable {
        let step = 0.5;
        let first = -12.0;
        let states = (0..49)
            .map(|k| {
                let s = first + step * k as f64;
                WheelsetContactState {
                    left: wheel(s, cone),
                    right: wheel(-s, cone),
                    left_flange: flange(7.0 + s),
                    right_flange: flange(7.0 - s),
                    roll_rad: 0.0,
                    rise_mm: 0.0,
                }
            })
            .collect();
        WheelsetContactTable::from_samples(first, step, states).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::section::Section;

    fn model_on<'a>(
        table: &'a WheelsetContactTable,
        irr: &'a Irregularity,
        section: &Section,
    ) -> VehicleModel<'a> {
        VehicleModel::new(
            &VehicleParams::default(),
            &TrackDynamics::default(),
            section,
            [table; 4],
            irr,
            -300.0,
            80.8e9,
            &DynamicsSettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn fast_cube_root_matches_the_library_root_to_1e_14() {
        let mut x = 1e-9;
        while x < 1e9 {
            for f in [1.0, 1.37, 2.0, 2.9, 5.3, 7.77] {
                let v = x * f;
                let (a, b) = (fast_cbrt(v), v.cbrt());
                assert!((a - b).abs() <= 1e-14 * b, "{v}: {a} vs {b}");
            }
            x *= 10.0;
        }
        assert_eq!(fast_cbrt(0.0), 0.0);
        assert!(fast_cbrt(f64::NAN).is_nan());
        assert_eq!(fast_cbrt(-8.0), -2.0);
    }

    #[test]
    fn tread_sine_and_cosine_from_the_table_samples_match_the_library() {
        let wheel = crate::profile::Profile::s1002();
        let table = crate::contact::geometry::build_table(
            &wheel,
            &wheel,
            &crate::profile::Profile::uic60(),
            &Default::default(),
            &Default::default(),
            &Default::default(),
        )
        .unwrap();
        let mut shift = table.first_shift_mm() - 1.0;
        while shift < table.last_shift_mm() + 1.0 {
            let at = table.at(shift);
            let st = at.state();
            for (side, c) in [st.left, st.right].iter().enumerate() {
                let (s, c2) = at.tread_sin_cos(side, c.contact_angle_rad);
                let (s0, c0) = c.contact_angle_rad.sin_cos();
                assert!(
                    (s - s0).abs() < 1e-15 && (c2 - c0).abs() < 1e-15,
                    "{shift} mm"
                );
            }
            shift += 0.0137;
        }
    }

    #[test]
    fn dof_tables_match_the_index_functions() {
        let lat: Vec<usize> = [0, bogie_dof(0), bogie_dof(1)]
            .into_iter()
            .chain((0..4).map(wheelset_dof))
            .collect();
        let mut sorted = lat.clone();
        sorted.sort();
        assert_eq!(sorted, LATERAL_BODY_DOFS.to_vec());
        let spin: Vec<usize> = (0..4).map(|w| wheelset_dof(w) + 2).collect();
        assert_eq!(spin, SPIN_DOFS.to_vec());
    }

    /// A flanging state on an irregular tight curve: every kind of coupling active.
    fn flanging_model_state<'a>(
        table: &'a WheelsetContactTable,
        irr: &'a Irregularity,
        section: &'a Section,
    ) -> (VehicleModel<'a>, VehicleState) {
        let mut m = model_on(table, irr, section);
        let mut st = m.geometric_state();
        let mut out = StepContacts::default();
        let mut s = 0.0;
        for _ in 0..3000 {
            m.step(&mut st, s, &mut out);
            s += m.speed_m_per_s() * m.time_step_s();
        }
        assert!(
            out.flange.iter().any(|f| f.active),
            "the test state must have flange contact"
        );
        (m, st)
    }

    fn tight_curve() -> Section {
        Section {
            length_m: 500.0,
            radius_m: Some(250.0),
            direction: CurveDirection::Right,
            cant_mm: 0.0,
            speed_kmh: 70.0,
        }
    }

    #[test]
    fn bogie_block_couples_its_wheelset_groups_only_through_the_frame() {
        let table = fixtures::coned_table(0.05);
        let irr = Irregularity::generate(3, 600.0, &Default::default()).unwrap();
        let section = tight_curve();
        let (mut m, st) = flanging_model_state(&table, &irr, &section);
        let mut out = StepContacts::default();
        m.evaluate::<true, true>(&st, 70.0, &mut out, true);
        m.assemble_jacobians();
        for b in 0..2 {
            for &i in &GROUP[0] {
                for &j in &GROUP[1] {
                    for mat in [&m.k_blk[b], &m.c_blk[b]] {
                        assert_eq!(mat[i * BLOCK + j], 0.0, "block {b} ({i}, {j})");
                        assert_eq!(mat[j * BLOCK + i], 0.0, "block {b} ({j}, {i})");
                    }
                }
            }
        }
    }

    #[test]
    fn the_jacobians_are_refreshed_every_20_ms_and_at_every_flange_change() {
        // Centred on straight perfect track nothing engages: a refresh every 16 steps.
        let table = fixtures::coned_table(0.05);
        let perfect = Irregularity::perfect();
        let straight = Section {
            radius_m: None,
            ..tight_curve()
        };
        let mut m = model_on(&table, &perfect, &straight);
        let mut st = VehicleState::default();
        let mut out = StepContacts::default();
        for k in 0..160 {
            m.step(&mut st, k as f64 * 0.03, &mut out);
        }
        assert_eq!(m.jacobian_refreshes(), 10);
        // Wheelsets thrown 8–9.5 mm sideways (the flanges close at 7 mm), the interval
        // made 1000 s: every refresh after the first is a change of the engaged set.
        let mut m = model_on(&table, &perfect, &straight);
        m.settings.jacobian_refresh_s = 1000.0;
        let mut st = VehicleState::default();
        for w in 0..4 {
            st.q[wheelset_dof(w)] = 8e-3 + 0.5e-3 * w as f64;
        }
        m.step(&mut st, 0.0, &mut out);
        assert!(out.flange.iter().any(|f| f.active));
        let before = m.jacobian_refreshes();
        let mut changes = 0;
        let mut set = m.lin.contact_set();
        for k in 1..2000 {
            m.step(&mut st, k as f64 * 0.025, &mut out);
            if m.lin.contact_set() != set {
                changes += 1;
                set = m.lin.contact_set();
            }
        }
        assert_eq!(set, 0, "the wheelsets must come off their flanges");
        assert!(
            changes >= 2,
            "the flanges must let go one by one: {changes}"
        );
        assert_eq!(m.jacobian_refreshes() - before, changes);
    }

    #[test]
    fn a_refresh_between_ages_assembles_the_linearisation_of_its_own_state() {
        // Evaluations skip the tread linearisation unless a refresh is due by age; a
        // contact change between ages must still assemble the state's own one (a stale
        // one would hold the creep terms of up to 16 steps before).
        // Wheelsets thrown onto their flanges on irregular straight track let go one by
        // one and touch again.
        let table = fixtures::coned_table(0.05);
        let irr = Irregularity::generate(3, 600.0, &Default::default()).unwrap();
        let straight = Section {
            radius_m: None,
            ..tight_curve()
        };
        let mut m = model_on(&table, &irr, &straight);
        let mut fresh = model_on(&table, &irr, &straight);
        let mut st = VehicleState::default();
        for w in 0..4 {
            st.q[wheelset_dof(w)] = 8e-3 + 0.5e-3 * w as f64;
        }
        let mut out = StepContacts::default();
        let ds = m.speed_m_per_s() * m.time_step_s();
        let mut s = 10.0;
        let (mut between_ages, mut aged) = (0, 0);
        for _ in 0..4000 {
            let before = st.clone();
            let (refreshes, age) = (m.jacobian_refreshes(), m.factor_age);
            m.step(&mut st, s, &mut out);
            if m.jacobian_refreshes() > refreshes {
                fresh.evaluate::<true, true>(&before, s, &mut out, true);
                fresh.assemble_jacobians();
                assert_eq!((m.k_blk, m.c_blk), (fresh.k_blk, fresh.c_blk), "at {s} m");
                if (age as f64) * m.time_step_s() < m.settings.jacobian_refresh_s - 1e-9 {
                    between_ages += 1;
                } else {
                    aged += 1;
                }
            }
            s += ds;
        }
        assert!(
            between_ages >= 2 && aged >= 100,
            "refreshes by contact change {between_ages}, by age {aged}"
        );
    }

    #[test]
    fn the_light_step_moves_the_vehicle_as_the_full_step_does() {
        // `step_with::<false, false>` leaves out the energy ledger and most of the
        // contact record; the motion and what a run sums at every step (shifts, yaws,
        // powers, engaged flanges) must stay the full step's to the bit. Into the tight
        // curve on irregular track from its geometric curving position: the leading
        // flanges engage and let go, so every contact branch runs in both.
        let table = fixtures::coned_table(0.05);
        let irr = Irregularity::generate(3, 600.0, &Default::default()).unwrap();
        let curve = tight_curve();
        let mut full = model_on(&table, &irr, &curve);
        let mut light = model_on(&table, &irr, &curve);
        let mut st = full.geometric_state();
        let mut st_light = st.clone();
        let (mut out, mut out_light) = (StepContacts::default(), StepContacts::default());
        let ds = full.speed_m_per_s() * full.time_step_s();
        let (mut engaged, mut changes, mut set) = (0, 0, 0u8);
        for k in 0..4000 {
            let s = 10.0 + ds * k as f64;
            full.step(&mut st, s, &mut out);
            light.step_with::<false, false>(&mut st_light, s, &mut out_light);
            assert_eq!(st, st_light, "at step {k}");
            assert_eq!(
                (out.shift_m, out.yaw_rad),
                (out_light.shift_m, out_light.yaw_rad)
            );
            for i in 0..8 {
                assert_eq!(out.tread[i].power_w, out_light.tread[i].power_w);
                let (f, fl) = (&out.flange[i], &out_light.flange[i]);
                assert_eq!((f.active, f.power_w), (fl.active, fl.power_w), "step {k}");
            }
            let now = (0..8).fold(0u8, |m, i| m | (u8::from(out.flange[i].active) << i));
            engaged += usize::from(now != 0);
            changes += usize::from(now != set);
            set = now;
        }
        assert!(
            engaged > 100 && changes > 4,
            "engaged {engaged}, changes {changes}"
        );
        assert_eq!(light.ledger(), EnergyLedger::default());
        assert!(full.ledger().friction_j > 0.0);
    }

    #[test]
    fn structured_block_solve_equals_dense_elimination() {
        let table = fixtures::coned_table(0.05);
        let irr = Irregularity::generate(3, 600.0, &Default::default()).unwrap();
        let section = tight_curve();
        let (mut m, st) = flanging_model_state(&table, &irr, &section);
        let mut out = StepContacts::default();
        m.evaluate::<true, true>(&st, 70.0, &mut out, true);
        m.assemble_jacobians();
        let dt = m.time_step_s();
        for (b, &o) in BLOCK_START.iter().enumerate() {
            let fast = solve_block(
                &m.k_blk[b],
                &m.c_blk[b],
                block_of(&m.mass, o),
                block_of(&m.force, o),
                block_of(&st.v, o),
                dt,
            );
            let mut dense = [0.0; BLOCK * BLOCK];
            let mut rhs = [0.0; BLOCK];
            for i in 0..BLOCK {
                let mut kv = 0.0;
                for j in 0..BLOCK {
                    let kij = m.k_blk[b][i * BLOCK + j];
                    dense[i * BLOCK + j] = dt * m.c_blk[b][i * BLOCK + j] + dt * dt * kij;
                    kv += kij * st.v[o + j];
                }
                dense[i * BLOCK + i] += m.mass[o + i];
                rhs[i] = dt * (m.force[o + i] - dt * kv);
            }
            solve_in_place(&mut dense, &mut rhs);
            let scale = rhs.iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
            assert!(scale > 0.0);
            for i in 0..BLOCK {
                assert!(
                    (fast[i] - rhs[i]).abs() <= 1e-10 * scale,
                    "block {b} dof {i}: {} vs {}",
                    fast[i],
                    rhs[i]
                );
            }
        }
    }

    /// The largest net force or moment on any coordinate at `st` with every velocity but
    /// the spins' zeroed, N or N·m.
    fn largest_static_force(m: &mut VehicleModel<'_>, st: &VehicleState) -> (f64, usize) {
        let mut rest = st.clone();
        for i in (0..N_DOF).filter(|i| !is_spin_dof(*i)) {
            rest.v[i] = 0.0;
        }
        m.perfect_track = true;
        m.evaluate::<true, true>(&rest, 0.0, &mut StepContacts::default(), false);
        m.perfect_track = false;
        (0..N_DOF)
            .map(|i| (m.force[i].abs(), i))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
    }

    #[test]
    fn an_iteration_stalls_after_200_steps_without_halving_its_change() {
        // A two-set chatter: the change alternates and never halves.
        let mut p = Progress::default();
        let steps = (1..)
            .find(|n| p.stalled(if n % 2 == 0 { 1e-6 } else { 0.7e-6 }))
            .unwrap();
        assert_eq!(steps, 1 + Progress::STALL_STEPS);
        // Slow but steady convergence, halving every 150 steps, never stalls.
        let mut p = Progress::default();
        let rate = 0.5f64.powf(1.0 / 150.0);
        assert!((0..20_000).all(|n| !p.stalled(rate.powi(n))));
        // A NaN change is no progress.
        let mut p = Progress::default();
        assert!(!p.stalled(1.0));
        assert!((0..Progress::STALL_STEPS).any(|_| p.stalled(f64::NAN)));
    }

    #[test]
    fn the_steady_solve_ends_in_the_static_equilibrium_the_dynamics_settle_to() {
        // On the tight curve the leading wheelsets run on their flanges: every force of
        // the model is engaged. The static equations are the reference: at the solve's
        // end no coordinate (spins included) may carry a net force above 5 N (the 1e-9
        // settling step times the stiffest coupling, the 100 MN/m flange connection, is
        // 0.1 N; measured 0.05 N).
        let table = fixtures::coned_table(0.05);
        let perfect = Irregularity::perfect();
        let section = tight_curve();
        let mut m = model_on(&table, &perfect, &section);
        let geometric = m.geometric_state();
        let (before, _) = largest_static_force(&mut m, &geometric);
        assert!(
            before > 1e3,
            "the geometric state is no equilibrium: {before} N"
        );
        let steady = m.steady_state(None).unwrap();
        let (after, dof) = largest_static_force(&mut m, &steady);
        assert!(after < 5.0, "{after} N left on coordinate {dof}");
        assert!(
            m.steady_steps() < 200,
            "{} pseudo-time steps (366 when the body settled by its own damping)",
            m.steady_steps()
        );
        // 30 s of the real dynamics on perfect track from the geometric state settle to
        // the same state (the damped motion of a stable vehicle, at 1.25 ms).
        let mut st = geometric;
        let mut out = StepContacts::default();
        let mut s = 0.0;
        m.perfect_track = true;
        for _ in 0..24_000 {
            m.step(&mut st, s, &mut out);
            s += m.speed_m_per_s() * m.time_step_s();
        }
        assert!(out.flange.iter().any(|f| f.active), "must run on a flange");
        for i in (0..N_DOF).filter(|i| !is_spin_dof(*i)) {
            assert!(
                (st.q[i] - steady.q[i]).abs() < 1e-6,
                "coordinate {i}: dynamics {:e}, steady solve {:e}",
                st.q[i],
                steady.q[i]
            );
        }
    }

    #[test]
    fn displaced_wheelsets_return_to_the_centre_of_straight_perfect_track() {
        let table = fixtures::coned_table(0.05);
        let irr = Irregularity::perfect();
        let section = Section {
            length_m: 500.0,
            radius_m: None,
            direction: CurveDirection::Right,
            cant_mm: 0.0,
            speed_kmh: 80.0,
        };
        let mut m = model_on(&table, &irr, &section);
        let mut st = VehicleState::default();
        for w in 0..4 {
            st.q[wheelset_dof(w)] = 3e-3;
        }
        let mut out = StepContacts::default();
        let mut s = 0.0;
        for _ in 0..8000 {
            m.step(&mut st, s, &mut out);
            s += m.speed_m_per_s() * m.time_step_s();
        }
        for w in 0..4 {
            assert!(
                st.q[wheelset_dof(w)].abs() < 2e-5,
                "wheelset {w}: {:e}",
                st.q[wheelset_dof(w)]
            );
            assert!(st.q[wheelset_dof(w) + 1].abs() < 1e-5);
        }
    }
}
