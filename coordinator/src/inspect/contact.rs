//! `wheelwear inspect contact --wheel P --rail P [--shift-mm FROM..TO:STEP]
//! [--yaw-mrad-per-mm K] [--json]`.

use anyhow::{Context, bail};
use clap::Args;
use serde_json::{Value, json};
use wheelwear::contact::conicity::equivalent_conicity;
use wheelwear::contact::geometry::{TableSettings, TrackGeometry, build_table_with_report};
use wheelwear::contact::hertz::Material;
use wheelwear::contact::table::{FlangeContact, WheelContact};
use wheelwear::profile::{ProfileKind, ProfileSettings, load_profile};

#[derive(Args)]
pub struct ContactArgs {
    /// Wheel profile (both wheels): `s1002` or a .csv/.prw file.
    #[arg(long)]
    pub wheel: String,
    /// Rail profile (both rails, the left mirrored): `uic60`/`60e1` or a .csv/.prr file.
    #[arg(long)]
    pub rail: String,
    /// Lateral shifts FROM..TO:STEP in mm (positive towards the right rail).
    #[arg(long, default_value = "-12..12:1", allow_hyphen_values = true)]
    pub shift_mm: String,
    /// Wheelset yaw per mm of shift, mrad/mm (yaw = K·shift).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub yaw_mrad_per_mm: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Amplitudes at which the equivalent conicity is reported, mm.
const AMPLITUDES_MM: [f64; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];

fn parse_shifts(s: &str) -> anyhow::Result<(f64, f64, f64)> {
    let err = || format!("--shift-mm {s:?}: expected FROM..TO:STEP in mm, e.g. -12..12:0.5");
    let (range, step) = s.split_once(':').with_context(err)?;
    let (from, to) = range.split_once("..").with_context(err)?;
    let num = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(from), Some(to), Some(step)) = (num(from), num(to), num(step)) else {
        bail!(err());
    };
    if !(step > 0.0 && to > from) {
        bail!("--shift-mm {s:?}: TO must exceed FROM and STEP must be positive");
    }
    Ok((from, to, step))
}

fn wheel_json(c: &WheelContact) -> Value {
    json!({
        "wheel_y_mm": c.wheel_y_mm,
        "rail_y_mm": c.rail_y_mm,
        "rolling_radius_mm": c.rolling_radius_mm,
        "contact_angle_rad": c.contact_angle_rad,
        "wheel_curvature_per_mm": c.wheel_curvature_per_mm,
        "rail_curvature_per_mm": c.rail_curvature_per_mm,
        "a_mm_per_cbrt_n": c.a_mm_per_cbrt_n,
        "b_mm_per_cbrt_n": c.b_mm_per_cbrt_n,
        "band_offset_mm": c.band_offset_mm,
        "c11": c.c11,
        "c22": c.c22,
        "c23": c.c23,
    })
}

fn flange_json(f: &FlangeContact) -> Value {
    json!({
        "gap_mm": f.gap_mm,
        "wheel_y_mm": f.contact.wheel_y_mm,
        "rail_y_mm": f.contact.rail_y_mm,
        "contact_angle_rad": f.contact.contact_angle_rad,
    })
}

pub fn run(a: ContactArgs) -> anyhow::Result<()> {
    let (from, to, step) = parse_shifts(&a.shift_mm)?;
    if !a.yaw_mrad_per_mm.is_finite() {
        bail!("--yaw-mrad-per-mm {}: must be finite", a.yaw_mrad_per_mm);
    }
    let ps = ProfileSettings::default();
    let wheel = load_profile(&a.wheel, ProfileKind::Wheel, &ps)?;
    let rail = load_profile(&a.rail, ProfileKind::Rail, &ps)?;
    let track = TrackGeometry::default();
    let material = Material::default();
    let settings = TableSettings {
        first_shift_mm: from,
        last_shift_mm: to,
        step_mm: step,
        yaw_rad_per_mm: a.yaw_mrad_per_mm * 1e-3,
        // The shifts asked for, not widened to the flange contacts.
        flange_engagement_mm: 0.0,
        ..TableSettings::default()
    };
    let (table, report) =
        build_table_with_report(&wheel, &wheel, &rail, &track, &material, &settings)?;
    // Conicity is a property of the unyawed wheelset, from the fine default table.
    let (fine, _) = build_table_with_report(
        &wheel,
        &wheel,
        &rail,
        &track,
        &material,
        &TableSettings::default(),
    )?;
    let conicity: Vec<(f64, f64)> = AMPLITUDES_MM
        .iter()
        .map(|&amp| equivalent_conicity(&fine, amp).map(|l| (amp, l)))
        .collect::<Result<_, _>>()?;
    let shifts: Vec<f64> = (0..table.states().len())
        .map(|i| from + i as f64 * step)
        .collect();
    if a.json {
        let rows: Vec<Value> = shifts
            .iter()
            .zip(table.states())
            .map(|(s, st)| {
                json!({
                    "shift_mm": s,
                    "left": wheel_json(&st.left),
                    "right": wheel_json(&st.right),
                    "left_flange": flange_json(&st.left_flange),
                    "right_flange": flange_json(&st.right_flange),
                    "roll_rad": st.roll_rad,
                    "rise_mm": st.rise_mm,
                })
            })
            .collect();
        let v = json!({
            "wheel": wheel.name(),
            "rail": rail.name(),
            "shifts": rows,
            "equivalent_conicity": conicity.iter().map(|(a, l)| json!({"amplitude_mm": a, "conicity": l})).collect::<Vec<_>>(),
            "jumps": report.jumps,
            "flange_contact_shift_mm": {
                "left": report.left_flange_contact_shift_mm,
                "right": report.right_flange_contact_shift_mm,
            },
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!(
        "contact of {} on {} (gauge {} mm, rails 1:{:.0}, back-to-back {} mm, r0 {} mm)",
        wheel.name(),
        rail.name(),
        track.gauge_mm,
        1.0 / track.rail_inclination,
        track.back_to_back_mm,
        track.nominal_radius_mm
    );
    println!(
        "{:>8} | {:>8} {:>8} {:>9} {:>7} | {:>8} {:>8} {:>9} {:>7} | {:>8} {:>8} | {:>9} {:>7}",
        "shift",
        "L y_w",
        "L y_r",
        "L r",
        "L δ",
        "R y_w",
        "R y_r",
        "R r",
        "R δ",
        "L gap",
        "R gap",
        "roll",
        "rise"
    );
    println!(
        "{:>8} | {:>8} {:>8} {:>9} {:>7} | {:>8} {:>8} {:>9} {:>7} | {:>8} {:>8} | {:>9} {:>7}",
        "mm", "mm", "mm", "mm", "rad", "mm", "mm", "mm", "rad", "mm", "mm", "mrad", "mm"
    );
    for (s, st) in shifts.iter().zip(table.states()) {
        println!(
            "{:8.2} | {:8.2} {:8.2} {:9.3} {:7.4} | {:8.2} {:8.2} {:9.3} {:7.4} | {:8.2} {:8.2} | {:9.4} {:7.3}",
            s,
            st.left.wheel_y_mm,
            st.left.rail_y_mm,
            st.left.rolling_radius_mm,
            st.left.contact_angle_rad,
            st.right.wheel_y_mm,
            st.right.rail_y_mm,
            st.right.rolling_radius_mm,
            st.right.contact_angle_rad,
            st.left_flange.gap_mm,
            st.right_flange.gap_mm,
            st.roll_rad * 1e3,
            st.rise_mm
        );
    }
    let fmt = |v: Option<f64>| v.map_or("beyond the table".to_string(), |x| format!("{x:.2} mm"));
    println!(
        "flange contact: left at {}, right at {}",
        fmt(report.left_flange_contact_shift_mm),
        fmt(report.right_flange_contact_shift_mm)
    );
    for j in &report.jumps {
        println!(
            "contact jump on the {:?} wheel between {:.2} and {:.2} mm: y {:.2} → {:.2} mm",
            j.side, j.from_shift_mm, j.to_shift_mm, j.from_wheel_y_mm, j.to_wheel_y_mm
        );
    }
    for (amp, l) in &conicity {
        println!("equivalent conicity at {amp} mm amplitude: {l:.4}");
    }
    Ok(())
}
