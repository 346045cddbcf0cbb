//! Track sections and lines (the paper's Fig. 2). A transition curve is a chain of
//! circular sections of different radii.

use serde::{Deserialize, Serialize};

/// Hand of a curve as seen in the direction of travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CurveDirection {
    Left,
    Right,
}

impl CurveDirection {
    /// The same curve seen from the other direction of travel.
    pub fn reversed(self) -> Self {
        match self {
            Self::Left => Self::Right,
            Self::Right => Self::Left,
        }
    }
}

/// One section of track with constant curvature, cant and speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// Length along the track, m.
    pub length_m: f64,
    /// Curve radius, m; `None` for straight track.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Hand of the curve in the line's A→B direction (ignored on straight track).
    #[serde(default = "default_direction")]
    pub direction: CurveDirection,
    /// Cant (superelevation of the outer rail), mm.
    #[serde(default)]
    pub cant_mm: f64,
    /// Running speed, km/h.
    pub speed_kmh: f64,
}

fn default_direction() -> CurveDirection {
    CurveDirection::Right
}

impl Section {
    pub fn is_straight(&self) -> bool {
        self.radius_m.is_none()
    }

    /// The section as run in the opposite direction: a right-hand curve becomes a
    /// left-hand one.
    pub fn reversed(&self) -> Self {
        Self {
            direction: self.direction.reversed(),
            ..*self
        }
    }

    /// The dynamics-relevant kind of this section (everything but its length).
    pub fn kind(&self) -> SectionKind {
        SectionKind {
            radius_m_bits: self.radius_m.map(f64::to_bits),
            direction: if self.is_straight() {
                CurveDirection::Right
            } else {
                self.direction
            },
            cant_mm_bits: self.cant_mm.to_bits(),
            speed_kmh_bits: self.speed_kmh.to_bits(),
        }
    }
}

/// Sections that share radius, hand, cant and speed produce the same wear load per
/// metre (eq 7); this key groups them. Floats are held as bits so the key is `Eq`,
/// `Hash` and `Ord` (a deterministic order for summing eq 8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SectionKind {
    radius_m_bits: Option<u64>,
    direction: CurveDirection,
    cant_mm_bits: u64,
    speed_kmh_bits: u64,
}

impl SectionKind {
    pub fn radius_m(&self) -> Option<f64> {
        self.radius_m_bits.map(f64::from_bits)
    }
    pub fn direction(&self) -> CurveDirection {
        self.direction
    }
    pub fn cant_mm(&self) -> f64 {
        f64::from_bits(self.cant_mm_bits)
    }
    pub fn speed_kmh(&self) -> f64 {
        f64::from_bits(self.speed_kmh_bits)
    }
    /// The same kind of track seen from the other direction of travel: a curve's hand
    /// flips, straight track stays (its kind has one hand).
    pub fn reversed(&self) -> Self {
        match self.radius_m_bits {
            None => *self,
            Some(_) => Self {
                direction: self.direction.reversed(),
                ..*self
            },
        }
    }
    /// A section of this kind with the given length.
    pub fn section(&self, length_m: f64) -> Section {
        Section {
            length_m,
            radius_m: self.radius_m(),
            direction: self.direction,
            cant_mm: self.cant_mm(),
            speed_kmh: self.speed_kmh(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reversing_a_curve_swaps_its_hand_but_not_its_kind_of_track() {
        let s = Section {
            length_m: 300.0,
            radius_m: Some(600.0),
            direction: CurveDirection::Right,
            cant_mm: 100.0,
            speed_kmh: 80.0,
        };
        let r = s.reversed();
        assert_eq!(r.direction, CurveDirection::Left);
        assert_eq!(r.radius_m, Some(600.0));
        assert_ne!(s.kind(), r.kind());
        assert_eq!(r.reversed().kind(), s.kind());
        assert_eq!(s.kind().section(300.0), s);
    }

    #[test]
    fn straight_sections_of_either_hand_are_one_kind() {
        let a = Section {
            length_m: 1.0,
            radius_m: None,
            direction: CurveDirection::Left,
            cant_mm: 0.0,
            speed_kmh: 120.0,
        };
        assert_eq!(a.kind(), a.reversed().kind());
    }
}
