//! `wheelwear inspect curving`: runs the vehicle–track model over one section and prints
//! per wheelset the mean lateral displacement and angle of attack, per wheel the flange
//! contact share, wear powers and wear mass rate, and the leading wheelset's wear load.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use wheelwear::contact::geometry::{TableSettings, TrackGeometry, build_table};
use wheelwear::contact::hertz::Material;
use wheelwear::profile::{Profile, ProfileKind, ProfileSettings, readers::read_profile};
use wheelwear::scenario::{ProfileSource, Scenario};
use wheelwear::track::section::{CurveDirection, Section};
use wheelwear::track::settings::TrackDynamics;
use wheelwear::vehicle::params::VehicleParams;
use wheelwear::wear::laws::EnergyLaw;
use wheelwear::wear::section::{ProfileGrid, SectionInput, SectionRunSettings, run_section};

#[derive(Clone, Copy, ValueEnum)]
enum Hand {
    Left,
    Right,
}

#[derive(Args)]
pub struct CurvingArgs {
    /// Scenario file (vehicle and profiles); default: benchmark vehicle on S1002/UIC60.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Curve radius, m, or `inf` for straight track.
    #[arg(long, allow_hyphen_values = true)]
    radius_m: String,
    /// Running speed, km/h.
    #[arg(long)]
    speed_kmh: f64,
    /// Cant (superelevation of the outer rail), mm.
    #[arg(long, default_value_t = 0.0)]
    cant_mm: f64,
    /// Hand of the curve as seen in the direction of travel.
    #[arg(long, value_enum, default_value_t = Hand::Right)]
    curve: Hand,
    /// Primary longitudinal stiffness per axle box s_x, MN/m (default: the vehicle's).
    #[arg(long)]
    sx_mn_per_m: Option<f64>,
    /// Primary lateral stiffness per axle box s_y, MN/m (default: the vehicle's).
    #[arg(long)]
    sy_mn_per_m: Option<f64>,
    /// Seed of the track irregularity.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Constant torque on every wheelset, N·m (negative: rolling resistance); default
    /// the wear model's (−200), so a section here wears as it does inside `simulate`.
    #[arg(
        long,
        default_value_t = wheelwear::mileage::model::WearModelSettings::default().torque_nm,
        allow_negative_numbers = true
    )]
    torque_nm: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

fn parse_radius(text: &str) -> anyhow::Result<Option<f64>> {
    if text.eq_ignore_ascii_case("inf") {
        return Ok(None);
    }
    let r: f64 = text
        .parse()
        .with_context(|| format!("--radius-m: `{text}` is neither a number nor `inf`"))?;
    if !(r.is_finite() && r > 0.0) {
        bail!("--radius-m must be positive (or `inf`), got {r}");
    }
    Ok(Some(r))
}

fn load_profile(src: ProfileSource, kind: ProfileKind) -> anyhow::Result<Profile> {
    match src {
        ProfileSource::Builtin(name) => Profile::builtin(name)
            .with_context(|| format!("built-in profile `{name}` is not known")),
        ProfileSource::File(path) => read_profile(&path, kind, &ProfileSettings::default())
            .with_context(|| format!("reading profile {}", path.display())),
    }
}

pub fn run(args: CurvingArgs) -> anyhow::Result<()> {
    let radius_m = parse_radius(&args.radius_m)?;
    let (mut vehicle, wheel, rail) = match &args.scenario {
        Some(path) => {
            let sc = Scenario::load(path)
                .with_context(|| format!("loading scenario {}", path.display()))?;
            let wheel = load_profile(sc.wheel_profile(), ProfileKind::Wheel)?;
            let rail = load_profile(sc.rail_profile(), ProfileKind::Rail)?;
            (sc.vehicle.clone(), wheel, rail)
        }
        None => (VehicleParams::default(), Profile::s1002(), Profile::uic60()),
    };
    for (name, v) in [
        ("--sx-mn-per-m", args.sx_mn_per_m),
        ("--sy-mn-per-m", args.sy_mn_per_m),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v > 0.0)
        {
            bail!("{name} must be positive, got {v}");
        }
    }
    if let Some(sx) = args.sx_mn_per_m {
        vehicle.primary.x.stiffness_n_per_m = sx * 1e6;
    }
    if let Some(sy) = args.sy_mn_per_m {
        vehicle.primary.y.stiffness_n_per_m = sy * 1e6;
    }
    let material = Material::default();
    let table = build_table(
        &wheel,
        &wheel,
        &rail,
        &TrackGeometry::default(),
        &material,
        &TableSettings::default(),
    )
    .context("building the contact table")?;
    let section = Section {
        length_m: 500.0,
        radius_m,
        direction: match args.curve {
            Hand::Left => CurveDirection::Left,
            Hand::Right => CurveDirection::Right,
        },
        cant_mm: args.cant_mm,
        speed_kmh: args.speed_kmh,
    };
    let law = EnergyLaw::default();
    let track = TrackDynamics::default();
    let input = SectionInput {
        section: &section,
        tables: [&table; 4],
        vehicle: &vehicle,
        track: &track,
        wear_law: &law,
        shear_modulus_pa: material.shear_modulus_pa(),
        grid: ProfileGrid::of(&wheel),
        torque_nm: args.torque_nm,
        seed: args.seed,
    };
    let run =
        run_section(&input, &SectionRunSettings::default(), None).context("inspect curving")?;
    let load = &run.load;
    let wheel_json = |d: &wheelwear::wear::section::WheelDiagnostics| {
        serde_json::json!({
            "flange_contact_share": d.flange_contact_share,
            "tread_power_w": d.tread_power_w,
            "flange_power_w": d.flange_power_w,
            "wear_mg_per_m": d.wear_mg_per_m,
        })
    };
    if args.json {
        let y: Vec<f64> = (0..load.wear_mg_per_m[0].len())
            .map(|i| load.y0_mm + i as f64 * load.dy_mm)
            .collect();
        let out = serde_json::json!({
            "wheelsets": load.wheelsets.iter().map(|d| serde_json::json!({
                "lateral_mm": d.lateral_mm,
                "angle_of_attack_mrad": d.angle_of_attack_mrad,
                "left": wheel_json(&d.left),
                "right": wheel_json(&d.right),
            })).collect::<Vec<_>>(),
            "leading_wear_load": {
                "y_mm": y,
                "left_mg_per_m": load.wear_mg_per_m[0],
                "right_mg_per_m": load.wear_mg_per_m[1],
            },
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "section: R = {}, {} km/h, cant {} mm, sampled {:.0} m",
            radius_m.map_or("inf".to_string(), |r| format!("{r} m")),
            args.speed_kmh,
            args.cant_mm,
            run.sampled_m
        );
        println!(
            "wheelset  lateral_mm  aoa_mrad | side  flange_share  tread_W  flange_W  wear_mg/m"
        );
        for (w, d) in load.wheelsets.iter().enumerate() {
            for (side, x) in [("left", &d.left), ("right", &d.right)] {
                println!(
                    "{w:8}  {:10.3}  {:8.3} | {side:5} {:12.3} {:8.1} {:9.1} {:10.4}",
                    d.lateral_mm,
                    d.angle_of_attack_mrad,
                    x.flange_contact_share,
                    x.tread_power_w,
                    x.flange_power_w,
                    x.wear_mg_per_m
                );
            }
        }
    }
    Ok(())
}
