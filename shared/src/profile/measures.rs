//! Wheel profile measures: flange height Sh, flange thickness Sd, flange steepness qR
//! and tread hollow depth, on new and worn profiles alike.
//!
//! All are taken on the wheel's own profile coordinates (y from the tread datum, z the
//! radius increase F): the datum stays 70 mm from the flange back, which does not wear.
//! - Sh = F(flange tip) − F(datum). Tread wear lowers F(datum), so Sh grows.
//! - Sd = y of the flange flank where F = F(datum) + 10 mm, minus y of the flange back.
//! - qR = lateral distance between that Sd point and the flank point 2 mm below the tip.
//! - Hollow: the depth of the worn tread below a straight edge laid parallel to the
//!   axle on the highest point of the tread's field side (the top of the "false
//!   flange"), i.e. the largest rise of F towards the field side within the tread
//!   region y ≥ `hollow_from_y_mm` (the false-flange depth of Sawley & Wu, Wear 258
//!   (2005) 1179–1186, as read by a hollow-wheel gauge). A new S1002, whose radius
//!   falls monotonically to the field edge, has hollow 0. The flange root is left out
//!   on purpose: a worn root is flange wear (Sd, qR), not a tread groove.

use serde::{Deserialize, Serialize};

use super::{Profile, ProfileKind};

/// Where the measures are taken.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MeasureSettings {
    /// y of the flange back (inner face), mm. Default -70 (EN 13715: the measuring
    /// circle lies 70 mm from the inner face).
    pub flange_back_y_mm: f64,
    /// Height above the measuring circle where Sd is measured, mm. Default 10 (EN 15313).
    pub sd_height_mm: f64,
    /// Depth below the flange tip of the qR flank point, mm. Default 2 (EN 15313).
    pub qr_depth_mm: f64,
    /// Flange-side end of the tread region the hollow is measured over, mm. Default −20:
    /// field side of the S1002 flange root (its root curve begins at y = −26, physics.md
    /// §1) and of the worn root contacts, flange side of the tread contacts on straight
    /// track (|y| ≲ 15). Smaller lets flange-root wear read as hollow.
    pub hollow_from_y_mm: f64,
}

impl Default for MeasureSettings {
    fn default() -> Self {
        Self {
            flange_back_y_mm: -70.0,
            sd_height_mm: 10.0,
            qr_depth_mm: 2.0,
            hollow_from_y_mm: -20.0,
        }
    }
}

/// The four permitted-dimension measures of a wheel profile, mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelMeasures {
    pub flange_height_mm: f64,
    pub flange_thickness_mm: f64,
    pub qr_mm: f64,
    pub hollow_mm: f64,
    /// Where the flange tip lies, mm (profile coordinates).
    pub flange_tip_y_mm: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeasureError {
    #[error("{0}: measures are defined for wheel profiles only")]
    NotAWheel(String),
    #[error("{name}: the tread datum y = 0 lies outside the profile ({y0_mm} .. {y1_mm} mm)")]
    NoDatum {
        name: String,
        y0_mm: f64,
        y1_mm: f64,
    },
    #[error("{name}: no flange found between y = {from_mm} and the datum")]
    NoFlange { name: String, from_mm: f64 },
    #[error("{name}: the flange flank never reaches F = {level_mm:.3} mm (needed for {what})")]
    NoFlankPoint {
        name: String,
        level_mm: f64,
        what: &'static str,
    },
}

impl WheelMeasures {
    pub fn of(p: &Profile, s: &MeasureSettings) -> Result<Self, MeasureError> {
        if p.kind() != ProfileKind::Wheel {
            return Err(MeasureError::NotAWheel(p.name().into()));
        }
        let name = p.name().to_string();
        if !(p.y0_mm() <= 0.0 && p.y_end_mm() >= 0.0) {
            return Err(MeasureError::NoDatum {
                name,
                y0_mm: p.y0_mm(),
                y1_mm: p.y_end_mm(),
            });
        }
        let f0 = p.height_at(0.0);
        let ys = p.y_mm();
        let zs = p.z_mm();
        // Flange tip: highest grid point flange-side of the datum, refined on the spline.
        let from = s.flange_back_y_mm.max(p.y0_mm());
        let (i_tip, _) = ys
            .iter()
            .zip(zs)
            .enumerate()
            .filter(|(_, (y, _))| **y >= from && **y < 0.0)
            .max_by(|a, b| a.1.1.total_cmp(b.1.1))
            .map(|(i, (_, z))| (i, *z))
            .ok_or(MeasureError::NoFlange {
                name: name.clone(),
                from_mm: from,
            })?;
        let lo = ys[i_tip.saturating_sub(1)].max(from);
        let hi = ys[(i_tip + 1).min(ys.len() - 1)];
        let y_tip = golden_max(|y| p.height_at(y), lo, hi);
        let f_tip = p.height_at(y_tip);
        if f_tip.is_nan() || f_tip <= f0 + s.sd_height_mm {
            return Err(MeasureError::NoFlange {
                name,
                from_mm: from,
            });
        }
        let y_sd = flank_crossing(p, y_tip, f0 + s.sd_height_mm).ok_or_else(|| {
            MeasureError::NoFlankPoint {
                name: name.clone(),
                level_mm: f0 + s.sd_height_mm,
                what: "Sd",
            }
        })?;
        let y_qr = flank_crossing(p, y_tip, f_tip - s.qr_depth_mm).ok_or_else(|| {
            MeasureError::NoFlankPoint {
                name: name.clone(),
                level_mm: f_tip - s.qr_depth_mm,
                what: "qR",
            }
        })?;
        // Hollow: largest rise of F towards the field side over the tread, on the grid.
        let mut lowest = f64::INFINITY;
        let mut hollow: f64 = 0.0;
        for (y, z) in ys.iter().zip(zs) {
            if *y < s.hollow_from_y_mm.max(y_tip) {
                continue;
            }
            lowest = lowest.min(*z);
            hollow = hollow.max(z - lowest);
        }
        Ok(Self {
            flange_height_mm: f_tip - f0,
            flange_thickness_mm: y_sd - s.flange_back_y_mm,
            qr_mm: y_sd - y_qr,
            hollow_mm: hollow,
            flange_tip_y_mm: y_tip,
        })
    }
}

/// First y on the field side of the tip where F falls to `level`, by grid scan and
/// bisection on the spline.
fn flank_crossing(p: &Profile, y_tip: f64, level: f64) -> Option<f64> {
    let step = p.dy_mm() * 0.5;
    let mut a = y_tip;
    while a < 0.0 {
        let b = (a + step).min(0.0);
        if p.height_at(b) <= level {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if p.height_at(m) > level {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        a = b;
    }
    None
}

fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s1002_new_wheel_dimensions_match_en_13715() {
        // physics.md §1: Sh 28.0, Sd 32.5, qR 10.8 mm for the new S1002.
        let m = WheelMeasures::of(&Profile::s1002(), &MeasureSettings::default()).unwrap();
        assert!(
            (m.flange_height_mm - 28.0).abs() < 0.05,
            "Sh {}",
            m.flange_height_mm
        );
        assert!(
            (m.flange_thickness_mm - 32.5).abs() < 0.05,
            "Sd {}",
            m.flange_thickness_mm
        );
        assert!((m.qr_mm - 10.8).abs() < 0.05, "qR {}", m.qr_mm);
        assert!((m.flange_tip_y_mm + 55.0).abs() < 0.1);
        assert_eq!(
            m.hollow_mm, 0.0,
            "the new S1002 falls monotonically to the field edge"
        );
    }

    #[test]
    fn tread_wear_raises_flange_height_and_hollow_by_the_groove_depth() {
        // A 1.5 mm deep cosine groove centred on the datum, 40 mm wide.
        let w = Profile::s1002();
        let new = WheelMeasures::of(&w, &MeasureSettings::default()).unwrap();
        let z: Vec<f64> = w
            .y_mm()
            .iter()
            .zip(w.z_mm())
            .map(|(y, z)| {
                let groove = if y.abs() < 20.0 {
                    0.75 * (1.0 + (std::f64::consts::PI * y / 20.0).cos())
                } else {
                    0.0
                };
                z - groove
            })
            .collect();
        let worn =
            WheelMeasures::of(&w.with_heights(z).unwrap(), &MeasureSettings::default()).unwrap();
        assert!((worn.flange_height_mm - (new.flange_height_mm + 1.5)).abs() < 1e-9);
        // The groove bottom sits 1.5 mm below the unworn tread; towards the field side the
        // new profile itself falls (≈0.2 mm from y=0 to y=20), which the hollow subtracts.
        let fall = w.height_at(0.0) - w.height_at(20.0);
        assert!(
            (worn.hollow_mm - (1.5 - fall)).abs() < 0.1,
            "hollow {} expected {}",
            worn.hollow_mm,
            1.5 - fall
        );
        // The flange is untouched, but Sd is measured 10 mm above the (lower) datum.
        assert!(worn.flange_thickness_mm > new.flange_thickness_mm);
    }

    #[test]
    fn flange_wear_thins_the_flange() {
        // Remove 2 mm laterally from the flank: the profile shifted towards the field
        // side on the flange only.
        let w = Profile::s1002();
        let z: Vec<f64> = w
            .y_mm()
            .iter()
            .map(|&y| {
                if y < -30.0 {
                    s_after_flank_wear(y)
                } else {
                    w.height_at(y)
                }
            })
            .collect();
        let m =
            WheelMeasures::of(&w.with_heights(z).unwrap(), &MeasureSettings::default()).unwrap();
        assert!(
            m.flange_thickness_mm < 32.5 - 1.0,
            "Sd {}",
            m.flange_thickness_mm
        );
    }

    fn s_after_flank_wear(y: f64) -> f64 {
        // The flank (y > -55) moved 2 mm towards the flange back, capped by the tread.
        let f = crate::profile::s1002::s1002_height_mm;
        if y > -55.0 {
            f(y + 2.0).min(f(y))
        } else {
            f(y)
        }
    }

    #[test]
    fn a_worn_flange_root_is_flange_wear_not_hollow() {
        // A 2 mm cosine dip dug into the flange root (y −32 … −22), the tread
        // untouched: the straight edge on the tread region sees no groove, while read
        // from the flange tip (the earlier definition) the dip passed for a hollow.
        let w = Profile::s1002();
        let z: Vec<f64> = w
            .y_mm()
            .iter()
            .zip(w.z_mm())
            .map(|(y, z)| {
                let u = (y + 27.0) / 5.0;
                if u.abs() < 1.0 {
                    z - 1.0 * (1.0 + (std::f64::consts::PI * u).cos())
                } else {
                    *z
                }
            })
            .collect();
        let worn = w.with_heights(z).unwrap();
        let m = WheelMeasures::of(&worn, &MeasureSettings::default()).unwrap();
        assert_eq!(m.hollow_mm, 0.0);
        let from_tip = MeasureSettings {
            hollow_from_y_mm: -70.0,
            ..MeasureSettings::default()
        };
        let old = WheelMeasures::of(&worn, &from_tip).unwrap();
        assert!(old.hollow_mm > 0.2, "hollow from the tip {}", old.hollow_mm);
    }

    #[test]
    fn rails_have_no_wheel_measures() {
        assert!(matches!(
            WheelMeasures::of(&Profile::uic60(), &MeasureSettings::default()),
            Err(MeasureError::NotAWheel(_))
        ));
    }
}
