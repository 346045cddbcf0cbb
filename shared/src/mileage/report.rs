//! Machine-readable and CSV forms of a wear-to-exhaustion result (what `wheelwear
//! simulate` prints and writes).

use serde_json::{Value, json};

use super::limits::{Condition, Dimensions};
use super::run::MileageResult;

/// Column name of a wheel in vehicle order: `ws<wheelset>_<left|right>`.
pub fn wheel_label(wheel: usize) -> String {
    format!(
        "ws{}_{}",
        wheel / 2,
        if wheel.is_multiple_of(2) {
            "left"
        } else {
            "right"
        }
    )
}

fn dims_json(d: &Dimensions) -> Value {
    json!({
        "flange_height_mm": d.flange_height_mm,
        "flange_thickness_mm": d.flange_thickness_mm,
        "qr_mm": d.qr_mm,
        "hollow_mm": d.hollow_mm,
    })
}

/// The dimensions of the worst wheel per condition (largest Sh and hollow, smallest Sd
/// and qR).
pub fn worst(wheels: &[Dimensions]) -> Dimensions {
    let mut w = Dimensions {
        flange_height_mm: f64::NEG_INFINITY,
        flange_thickness_mm: f64::INFINITY,
        qr_mm: f64::INFINITY,
        hollow_mm: f64::NEG_INFINITY,
    };
    for d in wheels {
        w.flange_height_mm = w.flange_height_mm.max(d.flange_height_mm);
        w.flange_thickness_mm = w.flange_thickness_mm.min(d.flange_thickness_mm);
        w.qr_mm = w.qr_mm.min(d.qr_mm);
        w.hollow_mm = w.hollow_mm.max(d.hollow_mm);
    }
    w
}

/// The result as JSON: `mileage_km` (null when capped), `governing`, `mu_km` (all four
/// conditions, null where not exhausted), `mu_wheel`, `capped`, `distance_km`, `steps`
/// (the number of wear steps) and `per_step` (distance, wear depth, the worst and
/// every wheel's four dimensions).
pub fn result_json(r: &MileageResult) -> Value {
    let mut mu = serde_json::Map::new();
    let mut mu_wheel = serde_json::Map::new();
    for c in Condition::ALL {
        mu.insert(c.name().into(), json!(r.mu_km[c.index()]));
        mu_wheel.insert(
            c.name().into(),
            json!(r.mu_wheel[c.index()].map(wheel_label)),
        );
    }
    let per_step: Vec<Value> = r
        .steps
        .iter()
        .map(|s| {
            json!({
                "step": s.step,
                "distance_km": s.distance_km,
                "max_wear_depth_mm": s.max_wear_depth_mm,
                "worst": dims_json(&worst(&s.wheels)),
                "wheels": s.wheels.iter().enumerate().map(|(w, d)| {
                    let mut v = dims_json(d);
                    v["wheel"] = json!(wheel_label(w));
                    v
                }).collect::<Vec<_>>(),
                "smoothing_rounds": s.smoothing_rounds,
                "smoothing_bound_hit": s.smoothing_bound_hit,
                "loads_computed": s.loads_computed,
                "loads_reused": s.loads_reused,
                "loads_mirrored": s.loads_mirrored,
                "updates": s.updates,
                "update_bound_hit": s.update_bound_hit,
                "updates_rejected": s.updates_rejected,
                "max_update_depth_mm": s.max_update_depth_mm,
            })
        })
        .collect();
    json!({
        "mileage_km": r.mileage_km,
        "governing": r.governing.map(Condition::name),
        "mu_km": mu,
        "mu_wheel": mu_wheel,
        "capped": r.capped,
        "distance_km": r.distance_km,
        "steps": r.steps.len(),
        "max_update_depth_mm": r.deepest_update().map(|(d, _)| d),
        "initial": dims_json(&worst(&r.initial)),
        "per_step": per_step,
    })
}

/// One CSV of wheel heights: `y_mm` then one column per wheel.
pub fn profiles_csv(y0_mm: f64, dy_mm: f64, z_mm: &[Vec<f64>]) -> String {
    let mut out = String::from("y_mm");
    for w in 0..z_mm.len() {
        out.push(',');
        out.push_str(&wheel_label(w));
    }
    out.push('\n');
    let n = z_mm.first().map_or(0, Vec::len);
    for i in 0..n {
        out.push_str(&format!("{}", y0_mm + i as f64 * dy_mm));
        for z in z_mm {
            out.push_str(&format!(",{:.6}", z[i]));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_labels_follow_the_vehicle_numbering() {
        assert_eq!(wheel_label(0), "ws0_left");
        assert_eq!(wheel_label(7), "ws3_right");
        let csv = profiles_csv(-1.0, 1.0, &[vec![0.5, 0.25, 0.0], vec![1.0, 2.0, 3.0]]);
        assert_eq!(
            csv,
            "y_mm,ws0_left,ws0_right\n-1,0.500000,1.000000\n0,0.250000,2.000000\n1,0.000000,3.000000\n"
        );
    }

    #[test]
    fn the_worst_wheel_per_condition_is_reported() {
        let d = |sh, sd, qr, h| Dimensions {
            flange_height_mm: sh,
            flange_thickness_mm: sd,
            qr_mm: qr,
            hollow_mm: h,
        };
        let w = worst(&[d(28.0, 30.0, 9.0, 0.1), d(29.0, 31.0, 8.0, 0.0)]);
        assert_eq!(w, d(29.0, 30.0, 8.0, 0.1));
    }
}
