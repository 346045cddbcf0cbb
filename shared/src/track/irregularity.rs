//! Lateral (alignment) irregularity of both rails, generated from the ERRI B176 / ORE B176
//! alignment spectral density (ERRI B176 RP1, 1989; e.g. Iwnicki, Handbook of Railway
//! Vehicle Dynamics, 2006, ch. 10)
//!
//! S(Ω) = A·Ωc² / ((Ω² + Ωr²)(Ω² + Ωc²)),  Ωc = 0.8246 rad/m, Ωr = 0.0206 rad/m,
//! A = 2.119e-7 m·rad (low level) or 6.125e-7 m·rad (high level),
//!
//! read as a one-sided density in m²/(rad/m). A realization is a sum of cosines
//! √(2·S(Ω_k)·ΔΩ)·cos(Ω_k·s + φ_k) with the phases φ_k drawn from a seeded ChaCha8 RNG,
//! one frequency per band drawn uniformly inside its band (so the signal is not periodic).
//!
//! The two rails: two independent realizations A(s), B(s) of the same density are mixed as
//! u_left = α·A + β·B, u_right = α·A − β·B with α = √((1+ρ)/2), β = √((1−ρ)/2). Each rail
//! then has exactly the B176 alignment density and the two are correlated by ρ; the track
//! centre line moves by α·A and the gauge varies by −2β·B.
//!
//! The signal is tabulated once per (seed, length) on a fine grid with a phasor recursion
//! (no trigonometric call per sample) and read back by linear interpolation, so evaluating
//! it in the integrator costs two table reads.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// Quality level of the B176 alignment density.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IrregularityLevel {
    /// Perfect track (no irregularity).
    None,
    /// ERRI B176 low level (good track): A = 2.119e-7 m·rad.
    Low,
    /// ERRI B176 high level (poor track): A = 6.125e-7 m·rad.
    High,
}

impl IrregularityLevel {
    /// Roughness constant A of the alignment density, m·rad (ERRI B176).
    pub fn roughness_m_rad(self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Low => 2.119e-7,
            Self::High => 6.125e-7,
        }
    }
}

/// ERRI B176 cut-off wavenumber Ωc, rad/m.
pub const B176_OMEGA_C_RAD_PER_M: f64 = 0.8246;
/// ERRI B176 cut-off wavenumber Ωr, rad/m.
pub const B176_OMEGA_R_RAD_PER_M: f64 = 0.0206;

/// One-sided ERRI B176 alignment density S(Ω), m²/(rad/m).
pub fn b176_alignment_psd(level: IrregularityLevel, omega_rad_per_m: f64) -> f64 {
    let oc2 = B176_OMEGA_C_RAD_PER_M * B176_OMEGA_C_RAD_PER_M;
    let or2 = B176_OMEGA_R_RAD_PER_M * B176_OMEGA_R_RAD_PER_M;
    let o2 = omega_rad_per_m * omega_rad_per_m;
    level.roughness_m_rad() * oc2 / ((o2 + or2) * (o2 + oc2))
}

/// How the irregularity is generated. Defaults follow the B176 range of validity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IrregularitySettings {
    /// Density level; default `low` (main lines in good condition).
    pub level: IrregularityLevel,
    /// Shortest wavelength generated, m; default 3 m (shorter alignment wavelengths carry
    /// negligible amplitude and are filtered by the contact patch and rail bending).
    pub min_wavelength_m: f64,
    /// Longest wavelength generated, m; default 150 m (longer waves are quasi-static
    /// curvature changes the curving solution follows).
    pub max_wavelength_m: f64,
    /// Number of cosine components per rail process; default 200. More components give a
    /// finer spectral resolution at proportionally higher set-up cost.
    pub components: usize,
    /// Correlation coefficient ρ between the two rails' alignment; default 0.8 (the rails
    /// are tied by sleepers and mostly move together; the remainder is gauge variation).
    pub rail_correlation: f64,
    /// Tabulation step along the track, m; default 0.2 m (15 points per shortest
    /// wavelength: cubic interpolation is then exact to < 0.1 %).
    pub grid_step_m: f64,
}

impl Default for IrregularitySettings {
    fn default() -> Self {
        Self {
            level: IrregularityLevel::Low,
            min_wavelength_m: 3.0,
            max_wavelength_m: 150.0,
            components: 200,
            rail_correlation: 0.8,
            grid_step_m: 0.2,
        }
    }
}

/// Why an irregularity could not be generated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IrregularityError {
    #[error(
        "irregularity wavelengths must satisfy 0 < min_wavelength_m < max_wavelength_m, got {min} and {max}"
    )]
    BadWavelengths { min: f64, max: f64 },
    #[error("irregularity rail_correlation must lie in [-1, 1], got {0}")]
    BadCorrelation(f64),
    #[error("irregularity grid_step_m must be positive and below min_wavelength_m/4, got {0}")]
    BadGridStep(f64),
    #[error("irregularity length must be positive and finite, got {0} m")]
    BadLength(f64),
    #[error("irregularity needs at least one component, got 0")]
    NoComponents,
}

/// A tabulated realization of the lateral irregularity of the left and right rail.
#[derive(Clone, Debug, PartialEq)]
pub struct Irregularity {
    step_m: f64,
    /// 1/step_m, 1/m.
    inv_step_per_m: f64,
    /// Per sample at s = k·step the interpolation's knot: the left rail's lateral
    /// displacement (m, positive to the right) and slope (m per sample step), then the
    /// right rail's, side by side for the integrator's lookups.
    knots: Vec<[f64; 4]>,
}

impl Irregularity {
    /// Perfect track of any length.
    pub fn perfect() -> Self {
        Self::of_samples(1.0, vec![0.0; 2], vec![0.0; 2])
    }

    /// The realization of the tabulated rails (at least two samples each, equally many).
    fn of_samples(step_m: f64, left_m: Vec<f64>, right_m: Vec<f64>) -> Self {
        let (ls, rs) = (central_slopes(&left_m), central_slopes(&right_m));
        let knots = (0..left_m.len())
            .map(|i| [left_m[i], ls[i], right_m[i], rs[i]])
            .collect();
        Self {
            step_m,
            inv_step_per_m: 1.0 / step_m,
            knots,
        }
    }

    /// Generates the realization for `seed` over `0 ≤ s ≤ length_m`. The same seed and
    /// settings give the same signal; a longer length extends it with the same start.
    pub fn generate(
        seed: u64,
        length_m: f64,
        settings: &IrregularitySettings,
    ) -> Result<Self, IrregularityError> {
        let s = settings;
        check(length_m, s)?;
        if s.level == IrregularityLevel::None {
            return Ok(Self::perfect());
        }
        let n = sample_count(length_m, s);
        Ok(Rails::generate(seed, n, s).irregularity(s))
    }

    /// [`Irregularity::generate`] through a small per-thread cache: a realization is a pure
    /// function of (seed, length, settings), and the mileage loop runs the same section
    /// kinds with the same seeds at every wear step, so generating each once saves the
    /// 200-component sums (≈ 2 ms per 550 m) on every later run. Holds the last
    /// [`IRREGULARITY_CACHE_ENTRIES`] realizations (48 B per 0.2 m sample at the
    /// defaults: values and slopes of both rails, and the two processes' samples that a
    /// later piece extends; 1.2 MB for a whole 5 000 m kind track).
    pub fn cached(
        seed: u64,
        length_m: f64,
        settings: &IrregularitySettings,
    ) -> Result<std::rc::Rc<Self>, IrregularityError> {
        Self::cached_to(seed, length_m, length_m, settings)
    }

    /// [`Irregularity::cached`], but only its first `reach_m` (at least) need be
    /// generated yet: the value equals the full realization's bit for bit at every
    /// s ≤ `reach_m`, and beyond its tabulated part it is held. A continued section
    /// kind samples its 5 000 m track piece by piece, often using only its first
    /// kilometre, so its realization is made (and extended) in pieces of
    /// [`PIECE_SAMPLES`] samples as the runs reach them.
    pub fn cached_to(
        seed: u64,
        length_m: f64,
        reach_m: f64,
        settings: &IrregularitySettings,
    ) -> Result<std::rc::Rc<Self>, IrregularityError> {
        let key = CacheKey::new(seed, length_m, settings);
        let s = settings;
        // The samples the reach needs (the knot beyond it too, whose slope is a
        // central difference only when its neighbour exists), in whole pieces.
        let full = sample_count(length_m, s);
        let need = |rails: Option<&Rails>| {
            let want = ((reach_m.max(0.0) / s.grid_step_m).ceil() as usize + 3)
                .div_ceil(PIECE_SAMPLES)
                * PIECE_SAMPLES;
            let have = rails.map_or(0, |r| r.a.len());
            (have < full && have < want).then_some(want.min(full))
        };
        let hit = CACHE.with_borrow(|c| {
            c.iter()
                .find(|e| e.key == key)
                .map(|e| (e.irr.clone(), need(Some(&e.rails))))
        });
        match hit {
            Some((irr, None)) => return Ok(irr),
            Some((_, Some(n))) => {
                let irr = CACHE.with_borrow_mut(|c| {
                    let e = c.iter_mut().find(|e| e.key == key)?;
                    e.rails.extend(seed, n, s);
                    e.irr = std::rc::Rc::new(e.rails.irregularity(s));
                    Some(e.irr.clone())
                });
                if let Some(irr) = irr {
                    return Ok(irr);
                }
            }
            None => {}
        }
        check(length_m, s)?;
        if s.level == IrregularityLevel::None {
            return Ok(std::rc::Rc::new(Self::perfect()));
        }
        let n = need(None).unwrap_or(full);
        let rails = Rails::generate(seed, n, s);
        let irr = std::rc::Rc::new(rails.irregularity(s));
        CACHE.with_borrow_mut(|c| {
            if c.len() >= IRREGULARITY_CACHE_ENTRIES {
                c.remove(0);
            }
            c.push(CacheEntry {
                key,
                rails,
                irr: irr.clone(),
            });
        });
        Ok(irr)
    }

    /// Lateral position and its derivative along the track (m, m/m) of the left and right
    /// rail at distance `s_m` (held constant beyond the tabulated length). Cubic Hermite
    /// interpolation with central-difference slopes: the slope is continuous, so the
    /// rail's lateral velocity V·du/ds has no jumps that would kick the stiff rail and
    /// flange connections at the tabulation frequency.
    #[inline(always)]
    pub fn at(&self, s_m: f64) -> [(f64, f64); 2] {
        let n = self.knots.len();
        let u = (s_m * self.inv_step_per_m).max(0.0);
        let k = (u as usize).min(n - 2);
        let t = (u - k as f64).min(1.0);
        let inv_h = self.inv_step_per_m;
        let ([yl0, ml0, yr0, mr0], [yl1, ml1, yr1, mr1]) = (self.knots[k], self.knots[k + 1]);
        [
            hermite(yl0, ml0, yl1, ml1, t, inv_h),
            hermite(yr0, mr0, yr1, mr1, t, inv_h),
        ]
    }

    /// Tabulated left and right rail displacements, m, at s = k·step.
    pub fn samples(&self) -> (Vec<f64>, Vec<f64>) {
        self.knots.iter().map(|k| (k[0], k[2])).unzip()
    }

    pub fn step_m(&self) -> f64 {
        self.step_m
    }
}

/// Why `settings` cannot make a realization of `length_m`, if they cannot.
fn check(length_m: f64, s: &IrregularitySettings) -> Result<(), IrregularityError> {
    if !(s.min_wavelength_m > 0.0 && s.max_wavelength_m > s.min_wavelength_m) {
        return Err(IrregularityError::BadWavelengths {
            min: s.min_wavelength_m,
            max: s.max_wavelength_m,
        });
    }
    if !(-1.0..=1.0).contains(&s.rail_correlation) {
        return Err(IrregularityError::BadCorrelation(s.rail_correlation));
    }
    if !(s.grid_step_m > 0.0 && s.grid_step_m <= s.min_wavelength_m / 4.0) {
        return Err(IrregularityError::BadGridStep(s.grid_step_m));
    }
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(IrregularityError::BadLength(length_m));
    }
    if s.components == 0 {
        return Err(IrregularityError::NoComponents);
    }
    Ok(())
}

/// Realizations a thread's cache holds (oldest dropped first): more than the directed
/// section kinds of a typical network.
pub const IRREGULARITY_CACHE_ENTRIES: usize = 64;

/// Everything a realization depends on, bit for bit.
#[derive(Clone, Copy, PartialEq, Eq)]
struct CacheKey {
    seed: u64,
    length_bits: u64,
    level: IrregularityLevel,
    wavelength_bits: [u64; 2],
    components: usize,
    correlation_bits: u64,
    grid_step_bits: u64,
}

impl CacheKey {
    fn new(seed: u64, length_m: f64, s: &IrregularitySettings) -> Self {
        Self {
            seed,
            length_bits: length_m.to_bits(),
            level: s.level,
            wavelength_bits: [s.min_wavelength_m.to_bits(), s.max_wavelength_m.to_bits()],
            components: s.components,
            correlation_bits: s.rail_correlation.to_bits(),
            grid_step_bits: s.grid_step_m.to_bits(),
        }
    }
}

/// A cached realization: the two processes' samples generated so far and the
/// irregularity made of them.
struct CacheEntry {
    key: CacheKey,
    rails: Rails,
    irr: std::rc::Rc<Irregularity>,
}

type Cache = Vec<CacheEntry>;

/// Samples a cached realization is generated (and extended) by: whole re-seeding blocks
/// of the cosine sums, so that a piece made later is the same, bit for bit, as if made
/// at once (410 m at the default step).
pub const PIECE_SAMPLES: usize = 8 * PHASOR_BLOCK;

/// Samples of a realization of `length_m`.
fn sample_count(length_m: f64, s: &IrregularitySettings) -> usize {
    (length_m / s.grid_step_m).ceil() as usize + 2
}

/// The two independent processes' samples (from 0) of which both rails are mixed.
struct Rails {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Rails {
    fn generate(seed: u64, n: usize, s: &IrregularitySettings) -> Self {
        let mut r = Self {
            a: Vec::new(),
            b: Vec::new(),
        };
        r.extend(seed, n, s);
        r
    }

    /// Extends both processes to `n` samples.
    fn extend(&mut self, seed: u64, n: usize, s: &IrregularitySettings) {
        for (stream, proc) in [(0, &mut self.a), (1, &mut self.b)] {
            let from = proc.len();
            if n > from {
                proc.resize(n, 0.0);
                cosine_sum(seed, stream, from, &mut proc[from..], s);
            }
        }
    }

    fn irregularity(&self, s: &IrregularitySettings) -> Irregularity {
        let alpha = ((1.0 + s.rail_correlation) / 2.0).sqrt();
        let beta = ((1.0 - s.rail_correlation) / 2.0).sqrt();
        let mix = |sign: f64| -> Vec<f64> {
            self.a
                .iter()
                .zip(&self.b)
                .map(|(a, b)| alpha * a + sign * (beta * b))
                .collect()
        };
        Irregularity::of_samples(s.grid_step_m, mix(1.0), mix(-1.0))
    }
}

thread_local! {
    static CACHE: std::cell::RefCell<Cache> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Slopes of the samples `y` per sample step by central differences (one-sided at the
/// ends), for the cubic Hermite interpolation.
fn central_slopes(y: &[f64]) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|i| {
            if i == 0 {
                y[1] - y[0]
            } else if i + 1 >= n {
                y[n - 1] - y[n - 2]
            } else {
                0.5 * (y[i + 1] - y[i - 1])
            }
        })
        .collect()
}

/// Cubic Hermite value and derivative between knots (y0, m0) and (y1, m1) at fraction
/// t of the step h (slopes m per step), given 1/h (a product, not a quotient: two per
/// wheelset and time step).
#[inline(always)] // into the processor-specific clones of a section run
fn hermite(y0: f64, m0: f64, y1: f64, m1: f64, t: f64, inv_h: f64) -> (f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1;
    let d = (6.0 * t2 - 6.0 * t) * y0
        + (3.0 * t2 - 4.0 * t + 1.0) * m0
        + (-6.0 * t2 + 6.0 * t) * y1
        + (3.0 * t2 - 2.0 * t) * m1;
    (v, d * inv_h)
}

/// One process: sum of cosines tabulated at k·step for k = from, from + 1, … into
/// `out` (zeros), `from` a multiple of [`PHASOR_BLOCK`] (or 0).
fn cosine_sum(seed: u64, stream: u64, from: usize, out: &mut [f64], s: &IrregularitySettings) {
    // A separate, reproducible stream per process; the seed keeps its own meaning.
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(stream + 1)));
    let two_pi = std::f64::consts::TAU;
    let o_min = two_pi / s.max_wavelength_m;
    let o_max = two_pi / s.min_wavelength_m;
    let d_o = (o_max - o_min) / s.components as f64;
    let waves: Vec<Wave> = (0..s.components)
        .map(|k| {
            let omega = o_min + d_o * (k as f64 + rng.random::<f64>());
            let phase = two_pi * rng.random::<f64>();
            let (ds_s, ds_c) = (omega * s.grid_step_m).sin_cos();
            Wave {
                omega_step: omega * s.grid_step_m,
                phase,
                amp: (2.0 * b176_alignment_psd(s.level, omega) * d_o).sqrt(),
                ds_s,
                ds_c,
            }
        })
        .collect();
    debug_assert_eq!(from % PHASOR_BLOCK, 0);
    // Four waves at a time: four independent phasor recursions in flight instead of one
    // long chain of dependent products. Every sample still adds the waves in their
    // order, so the sums are those of one wave after the other, bit for bit.
    let (quads, rest) = waves.as_chunks::<4>();
    for quad in quads {
        add_waves(out, from, quad);
    }
    for wave in rest {
        add_waves(out, from, std::array::from_ref(wave));
    }
}

/// One cosine component of a process: Ω·step, phase, amplitude and the rotation
/// e^{iΩ·step} of its phasor.
#[derive(Clone, Copy)]
struct Wave {
    omega_step: f64,
    phase: f64,
    amp: f64,
    ds_s: f64,
    ds_c: f64,
}

/// Samples between re-seedings of the phasor recursions.
const PHASOR_BLOCK: usize = 256;

/// Adds `waves` (in their order, at every sample) to `out`, which holds the samples
/// from `from` on. Phasor recursion z_{i+1} = z_i·e^{iΩΔs}, re-seeded every
/// [`PHASOR_BLOCK`] samples so rounding never accumulates.
#[inline(always)]
fn add_waves<const N: usize>(out: &mut [f64], from: usize, waves: &[Wave; N]) {
    let n = out.len();
    let mut i = 0;
    while i < n {
        let mut zs = [0.0; N];
        let mut zc = [0.0; N];
        for (k, w) in waves.iter().enumerate() {
            (zs[k], zc[k]) = (w.omega_step * (from + i) as f64 + w.phase).sin_cos();
        }
        let end = (i + PHASOR_BLOCK).min(n);
        for v in &mut out[i..end] {
            for (k, w) in waves.iter().enumerate() {
                *v += w.amp * zc[k];
                let nc = zc[k] * w.ds_c - zs[k] * w.ds_s;
                zs[k] = zs[k] * w.ds_c + zc[k] * w.ds_s;
                zc[k] = nc;
            }
        }
        i = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variance(x: &[f64]) -> f64 {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
    }

    #[test]
    fn same_seed_gives_the_same_irregularity_and_another_seed_does_not() {
        let s = IrregularitySettings::default();
        let a = Irregularity::generate(7, 300.0, &s).unwrap();
        let b = Irregularity::generate(7, 300.0, &s).unwrap();
        let c = Irregularity::generate(8, 300.0, &s).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.samples().0, c.samples().0);
    }

    #[test]
    fn cached_realizations_equal_generated_ones_and_depend_on_every_setting() {
        let s = IrregularitySettings::default();
        let a = Irregularity::cached(11, 250.0, &s).unwrap();
        let b = Irregularity::cached(11, 250.0, &s).unwrap();
        assert!(
            std::rc::Rc::ptr_eq(&a, &b),
            "the second call is a cache hit"
        );
        assert_eq!(*a, Irregularity::generate(11, 250.0, &s).unwrap());
        let high = IrregularitySettings {
            level: IrregularityLevel::High,
            ..s
        };
        let c = Irregularity::cached(11, 250.0, &high).unwrap();
        assert_eq!(*c, Irregularity::generate(11, 250.0, &high).unwrap());
        assert_ne!(*a, *c);
        assert_ne!(*a, *Irregularity::cached(12, 250.0, &s).unwrap());
        let bad = IrregularitySettings {
            rail_correlation: 2.0,
            ..s
        };
        assert!(Irregularity::cached(11, 250.0, &bad).is_err());
    }

    #[test]
    fn a_realization_made_in_pieces_equals_the_one_made_at_once_wherever_it_reaches() {
        let s = IrregularitySettings::default();
        let length_m = 2_000.0;
        let whole = Irregularity::generate(21, length_m, &s).unwrap();
        // A short reach, then one inside the same piece (a hit), then past it: two
        // pieces (819 m at 0.2 m steps), then the rest.
        let first = Irregularity::cached_to(21, length_m, 100.0, &s).unwrap();
        let again = Irregularity::cached_to(21, length_m, 300.0, &s).unwrap();
        assert!(
            std::rc::Rc::ptr_eq(&first, &again),
            "the first piece reaches 300 m"
        );
        let second = Irregularity::cached_to(21, length_m, 500.0, &s).unwrap();
        assert_eq!(second.knots.len(), 2 * PIECE_SAMPLES);
        for (irr, reach_m) in [(&first, 300.0), (&second, 500.0)] {
            assert!(irr.knots.len() < whole.knots.len());
            let mut x = 0.0;
            while x <= reach_m {
                let (got, want) = (irr.at(x), whole.at(x));
                assert!(
                    got.iter()
                        .zip(&want)
                        .all(|(g, w)| g.0.to_bits() == w.0.to_bits()
                            && g.1.to_bits() == w.1.to_bits()),
                    "at {x} m: {got:?} against {want:?}"
                );
                x += 0.173;
            }
        }
        // Reaching the end makes it whole; so does the plain cache.
        let all = Irregularity::cached_to(21, length_m, length_m, &s).unwrap();
        assert_eq!(*all, whole);
        assert_eq!(*Irregularity::cached(21, length_m, &s).unwrap(), whole);
        // A bad length is refused whatever the reach.
        assert!(Irregularity::cached_to(21, -1.0, 10.0, &s).is_err());
    }

    #[test]
    fn rail_variance_matches_the_integral_of_the_b176_density() {
        // Analytic variance of the band-limited density (numerical quadrature, fine grid),
        // against the ensemble variance over many seeds and a long track.
        let s = IrregularitySettings::default();
        let o_min = std::f64::consts::TAU / s.max_wavelength_m;
        let o_max = std::f64::consts::TAU / s.min_wavelength_m;
        let m = 200_000;
        let h = (o_max - o_min) / m as f64;
        let expected: f64 = (0..m)
            .map(|i| b176_alignment_psd(s.level, o_min + (i as f64 + 0.5) * h) * h)
            .sum();
        let mut got = 0.0;
        let seeds = 40;
        for seed in 0..seeds {
            let irr = Irregularity::generate(seed, 3000.0, &s).unwrap();
            got += variance(&irr.samples().0) / seeds as f64;
        }
        // Long waves (150 m) inside 3 km and 40 seeds: ensemble spread ~ 10 %.
        assert!(
            (got / expected - 1.0).abs() < 0.15,
            "variance {got:e} vs {expected:e}"
        );
        // Good track: standard deviation of the alignment of order 1 mm.
        assert!(expected.sqrt() > 0.3e-3 && expected.sqrt() < 3e-3);
    }

    #[test]
    fn rails_are_correlated_as_configured() {
        let s = IrregularitySettings::default();
        let irr = Irregularity::generate(3, 5000.0, &s).unwrap();
        let (l, r) = irr.samples();
        let ml = l.iter().sum::<f64>() / l.len() as f64;
        let mr = r.iter().sum::<f64>() / r.len() as f64;
        let cov: f64 = l
            .iter()
            .zip(&r)
            .map(|(a, b)| (a - ml) * (b - mr))
            .sum::<f64>()
            / l.len() as f64;
        let rho = cov / (variance(&l) * variance(&r)).sqrt();
        assert!((rho - 0.8).abs() < 0.1, "rho = {rho}");
    }

    #[test]
    fn interpolation_reproduces_the_samples_with_a_continuous_slope() {
        let s = IrregularitySettings::default();
        let irr = Irregularity::generate(1, 100.0, &s).unwrap();
        let (l, r) = irr.samples();
        let [(yl, dl), (yr, _)] = irr.at(10.0 * s.grid_step_m);
        assert!((yl - l[10]).abs() < 1e-15 && (yr - r[10]).abs() < 1e-15);
        assert!((dl - (l[11] - l[9]) / (2.0 * s.grid_step_m)).abs() < 1e-12);
        // Between samples the slope matches the finite difference of the interpolant.
        let h = 1e-6;
        let s_mid = 10.37 * s.grid_step_m;
        let (a, _) = irr.at(s_mid - h)[0];
        let (b, _) = irr.at(s_mid + h)[0];
        let (_, d) = irr.at(s_mid)[0];
        assert!((d - (b - a) / (2.0 * h)).abs() < 1e-6 * d.abs().max(1e-6));
        let none = IrregularitySettings {
            level: IrregularityLevel::None,
            ..s
        };
        assert_eq!(
            Irregularity::generate(1, 100.0, &none).unwrap().at(50.0),
            [(0.0, 0.0); 2]
        );
    }

    #[test]
    fn bad_settings_are_refused() {
        let s = IrregularitySettings {
            rail_correlation: 1.5,
            ..Default::default()
        };
        assert_eq!(
            Irregularity::generate(0, 10.0, &s),
            Err(IrregularityError::BadCorrelation(1.5))
        );
    }
}
