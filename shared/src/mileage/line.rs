//! A specified line (the paper's section 2.3): track sections between terminals A and
//! B, run back and forth. Per wear step the vehicle covers ΔS, split between the two
//! directions equally (it shuttles A→B→A without being turned, so B→A runs it with
//! its last wheelset leading and every curve's hand flipped). The lengths l_j per
//! section kind and direction follow from the line's composition (eq 8).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::track::section::{CurveDirection, Section, SectionKind};
use crate::wear::step::Orientation;

/// Metres run on one section kind (seen in the direction of travel) with one end of the
/// vehicle leading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TravelLength {
    pub kind: SectionKind,
    pub orientation: Orientation,
    pub metres: f64,
}

/// Lengths of one round trip A→B→A, merged per (kind, orientation) and sorted by it
/// (the fixed order eq 8 is summed in).
pub fn round_trip_lengths(sections_a_to_b: &[Section]) -> Vec<TravelLength> {
    let mut acc: BTreeMap<(SectionKind, Orientation), f64> = BTreeMap::new();
    for s in sections_a_to_b {
        *acc.entry((s.kind(), Orientation::Forward)).or_insert(0.0) += s.length_m;
    }
    // B→A meets the sections in reverse, but its lengths are summed in the A→B order
    // too, so a kind's reversed length is its mirror image's forward length to the bit
    // (`MileageSettings::mirror_reversed_runs` asks for that).
    for s in sections_a_to_b {
        *acc.entry((s.reversed().kind(), Orientation::Reversed))
            .or_insert(0.0) += s.length_m;
    }
    acc.into_iter()
        .map(|((kind, orientation), metres)| TravelLength {
            kind,
            orientation,
            metres,
        })
        .collect()
}

/// The lengths of a wear step of `step_km` on a line shuttled back and forth: the round
/// trip scaled to the step's distance (partial trips counted pro rata).
pub fn step_lengths(sections_a_to_b: &[Section], step_km: f64) -> Vec<TravelLength> {
    let trip: f64 = sections_a_to_b.iter().map(|s| s.length_m).sum::<f64>() * 2.0;
    let scale = if trip > 0.0 {
        step_km * 1e3 / trip
    } else {
        0.0
    };
    round_trip_lengths(sections_a_to_b)
        .into_iter()
        .map(|t| TravelLength {
            metres: t.metres * scale,
            ..t
        })
        .collect()
}

/// Average travelling speed of eq 1, km/h: (1/L)∫|v(s)| ds over the line.
pub fn average_speed_kmh(sections: &[Section]) -> f64 {
    let length: f64 = sections.iter().map(|s| s.length_m).sum();
    if length <= 0.0 {
        return 0.0;
    }
    sections
        .iter()
        .map(|s| s.speed_kmh.abs() * s.length_m)
        .sum::<f64>()
        / length
}

/// The simplified constant-velocity operation of section 2.3: every section at the
/// line's eq 1 average speed.
pub fn with_average_speed(sections: &[Section]) -> Vec<Section> {
    let v = average_speed_kmh(sections);
    sections
        .iter()
        .map(|s| Section { speed_kmh: v, ..*s })
        .collect()
}

/// Name of the built-in example line.
pub const REGIONAL_LINE_NAME: &str = "regional";

/// The built-in example: a curvy single-track regional line, 21.1 km A→B, 31 % of it in
/// curves (R 300–1200 m, both hands), straights at 100 km/h. Cants follow the usual
/// practice of a cant deficiency of 20–50 mm at line speed (equilibrium cant
/// 11.8·v²/R mm with v in km/h, R in m): R 1200 m 100 km/h cant 80 mm (deficiency
/// 18 mm), R 600 m 80 km/h 100 mm (26 mm), R 400 m 70 km/h 110 mm (35 mm), R 300 m
/// 60 km/h 120 mm (22 mm). Transitions are left out: they are short beside the arcs,
/// and each extra arc radius is another section kind to simulate.
pub fn regional_line() -> Vec<Section> {
    let straight = |length_m| Section {
        length_m,
        radius_m: None,
        direction: CurveDirection::Right,
        cant_mm: 0.0,
        speed_kmh: 100.0,
    };
    let curve = |length_m, radius_m, direction, cant_mm, speed_kmh| Section {
        length_m,
        radius_m: Some(radius_m),
        direction,
        cant_mm,
        speed_kmh,
    };
    use CurveDirection::{Left, Right};
    vec![
        straight(2500.0),
        curve(900.0, 1200.0, Right, 80.0, 100.0),
        straight(1800.0),
        curve(800.0, 600.0, Left, 100.0, 80.0),
        straight(1200.0),
        curve(600.0, 400.0, Right, 110.0, 70.0),
        curve(500.0, 300.0, Left, 120.0, 60.0),
        straight(700.0),
        curve(450.0, 300.0, Right, 120.0, 60.0),
        curve(650.0, 400.0, Left, 110.0, 70.0),
        straight(2600.0),
        curve(1000.0, 600.0, Right, 100.0, 80.0),
        straight(3000.0),
        curve(800.0, 1200.0, Left, 80.0, 100.0),
        straight(1800.0),
        curve(900.0, 600.0, Left, 100.0, 80.0),
        straight(900.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_round_trip_runs_every_metre_once_each_way_with_curve_hands_flipped() {
        use CurveDirection::{Left, Right};
        let line = regional_line();
        let length: f64 = line.iter().map(|s| s.length_m).sum();
        assert!((length - 21_100.0).abs() < 1e-9, "{length}");
        let curves: f64 = line
            .iter()
            .filter(|s| !s.is_straight())
            .map(|s| s.length_m)
            .sum();
        assert!(
            (curves / length - 6600.0 / 21_100.0).abs() < 1e-12,
            "{}",
            curves / length
        );
        let trip = round_trip_lengths(&line);
        let total: f64 = trip.iter().map(|t| t.metres).sum();
        assert!((total - 2.0 * length).abs() < 1e-9);
        // Right-hand R 1200 (900 m A→B) is a left-hand R 1200 on the way back; the
        // left-hand R 1200 (800 m) a right-hand one.
        let get = |radius: f64, dir: CurveDirection, o: Orientation| -> f64 {
            trip.iter()
                .filter(|t| {
                    t.kind.radius_m() == Some(radius)
                        && t.kind.direction() == dir
                        && t.orientation == o
                })
                .map(|t| t.metres)
                .sum()
        };
        assert_eq!(get(1200.0, Right, Orientation::Forward), 900.0);
        assert_eq!(get(1200.0, Left, Orientation::Reversed), 900.0);
        assert_eq!(get(1200.0, Right, Orientation::Reversed), 800.0);
        // Sorted, unique keys.
        for w in trip.windows(2) {
            assert!((w[0].kind, w[0].orientation) < (w[1].kind, w[1].orientation));
        }
    }

    #[test]
    fn a_step_covers_exactly_its_distance() {
        let l = step_lengths(&regional_line(), 1500.0);
        let total: f64 = l.iter().map(|t| t.metres).sum();
        assert!((total - 1.5e6).abs() < 1e-6, "{total}");
    }

    #[test]
    fn eq1_average_speed_is_the_length_weighted_mean() {
        let s = |l, v| Section {
            length_m: l,
            radius_m: None,
            direction: CurveDirection::Right,
            cant_mm: 0.0,
            speed_kmh: v,
        };
        let line = [s(1000.0, 100.0), s(3000.0, 60.0)];
        assert!((average_speed_kmh(&line) - 70.0).abs() < 1e-12);
        assert!(
            with_average_speed(&line)
                .iter()
                .all(|x| x.speed_kmh == 70.0)
        );
    }
}
