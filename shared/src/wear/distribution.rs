//! Distribution of the mass worn off at one contact over the profile elements, by
//! slices of the Hertz pressure ellipsoid (the paper's eq 5).
//!
//! The pressure p = p0·√(1 − x²/a² − y²/b²) integrated along x gives a lateral load
//! ∝ (1 − u²), u = y/b. The volume between the planes u1 < u2 is therefore
//! λ(u1, u2) = G(u2) − G(u1), G(u) = ½ + ¾·(u − u³/3) on [−1, 1] (G(−1) = 0, G(1) = 1),
//! and λ_i = V_i/V is the share of element i.

/// Cumulative slice weight G(u) of the pressure ellipsoid, u = y/b clamped to [−1, 1].
pub fn cumulative_slice_weight(u: f64) -> f64 {
    let u = u.clamp(-1.0, 1.0);
    0.5 + 0.75 * (u - u * u * u * (1.0 / 3.0))
}

/// Share λ of the ellipsoid's volume between the lateral planes u1 < u2 (u = y/b).
pub fn slice_weight(u1: f64, u2: f64) -> f64 {
    cumulative_slice_weight(u2) - cumulative_slice_weight(u1)
}

/// Adds `mass` to the elements of `load` that the contact band
/// [centre − half_width, centre + half_width] covers, element i holding the interval
/// [y0 + i·dy − dy/2, y0 + i·dy + dy/2] (mm), with the weights λ_i of eq 5.
///
/// The total added is `mass`: a band partly beyond the profile's ends is renormalised
/// over the part that lies on it; a band wholly beyond an end, and a band of zero
/// width, put all the mass on the element nearest the centre. Nothing is added for an
/// empty profile or non-finite inputs (a NaN mass would poison every later step).
#[inline(always)] // into the processor-specific clones of a section run
pub fn deposit(
    load: &mut [f64],
    y0_mm: f64,
    dy_mm: f64,
    centre_mm: f64,
    half_width_mm: f64,
    mass: f64,
) {
    let n = load.len();
    if n == 0
        || !(y0_mm.is_finite()
            && dy_mm.is_finite()
            && dy_mm > 0.0
            && centre_mm.is_finite()
            && half_width_mm.is_finite()
            && mass.is_finite())
    {
        return;
    }
    let nearest = |y: f64| -> usize {
        let i = ((y - y0_mm) / dy_mm).round();
        if i <= 0.0 {
            0
        } else if i >= (n - 1) as f64 {
            n - 1
        } else {
            i as usize
        }
    };
    let h = half_width_mm.abs();
    if h == 0.0 {
        load[nearest(centre_mm)] += mass;
        return;
    }
    // Elements the band can touch: edges at y0 + (i ± ½)·dy.
    let lo = (centre_mm - h - y0_mm) / dy_mm + 0.5;
    let hi = (centre_mm + h - y0_mm) / dy_mm + 0.5;
    if hi <= 0.0 || lo >= n as f64 {
        load[nearest(centre_mm)] += mass;
        return;
    }
    let first = if lo <= 0.0 { 0 } else { lo.floor() as usize };
    let last = if hi >= n as f64 {
        n - 1
    } else {
        (hi.ceil() as usize).saturating_sub(1).min(n - 1)
    };
    // Cumulative weight at the left edge of element i; the elements' weights are the
    // differences of neighbouring edges, so each edge is evaluated once and the covered
    // share telescopes to the two outer edges.
    let inv_h = 1.0 / h;
    let edge = |i: usize| {
        let left = y0_mm + (i as f64 - 0.5) * dy_mm;
        cumulative_slice_weight((left - centre_mm) * inv_h)
    };
    let g_first = edge(first);
    let covered = edge(last + 1) - g_first;
    if covered.is_nan() || covered <= 0.0 {
        load[nearest(centre_mm)] += mass;
        return;
    }
    let scale = mass / covered;
    let mut g_prev = g_first;
    for (i, slot) in load.iter_mut().enumerate().take(last + 1).skip(first) {
        let g = edge(i + 1);
        *slot += (g - g_prev) * scale;
        g_prev = g;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(v: &[f64]) -> f64 {
        v.iter().sum()
    }

    #[test]
    fn slice_weights_of_the_whole_ellipsoid_sum_to_one() {
        assert_eq!(cumulative_slice_weight(-1.0), 0.0);
        assert_eq!(cumulative_slice_weight(1.0), 1.0);
        assert!((cumulative_slice_weight(0.0) - 0.5).abs() < 1e-15);
        // Ten equal slices across the ellipsoid.
        let w: Vec<f64> = (0..10)
            .map(|i| slice_weight(-1.0 + 0.2 * i as f64, -0.8 + 0.2 * i as f64))
            .collect();
        assert!((total(&w) - 1.0).abs() < 1e-14);
        // The central slice of width 2Δ holds (3/2)Δ − Δ³/2 (∫ ¾(1 − u²) du).
        let d = 0.1;
        assert!((slice_weight(-d, d) - (1.5 * d - 0.5 * d * d * d)).abs() < 1e-15);
    }

    #[test]
    fn deposit_conserves_mass_and_weights_match_slice_volumes() {
        let mut load = vec![0.0; 41];
        // Profile y from −20 to +20 mm at 1 mm; band 6 mm wide centred on an element.
        deposit(&mut load, -20.0, 1.0, 3.0, 3.0, 2.5);
        assert!((total(&load) - 2.5).abs() < 1e-14);
        // Element at y = 3 covers u ∈ [−1/6, 1/6].
        let centre = slice_weight(-1.0 / 6.0, 1.0 / 6.0) * 2.5;
        assert!((load[23] - centre).abs() < 1e-14);
        // Elements at y = 0 and 6 cover u ∈ [−1, −5/6] and [5/6, 1]: the thin rims.
        assert!((load[20] - slice_weight(-1.0, -5.0 / 6.0) * 2.5).abs() < 1e-14);
        assert_eq!(load[19], 0.0);
        assert_eq!(load[27], 0.0);
    }

    #[test]
    fn symmetric_band_gives_symmetric_weights() {
        let mut load = vec![0.0; 21];
        deposit(&mut load, -10.0, 1.0, 0.0, 4.3, 1.0);
        for i in 0..=10 {
            assert!((load[10 - i] - load[10 + i]).abs() < 1e-15, "element ±{i}");
        }
        // Peak at the centre, falling outwards.
        for i in 0..5 {
            assert!(load[10 + i] > load[11 + i]);
        }
    }

    #[test]
    fn narrow_band_inside_one_element_puts_all_mass_there() {
        let mut load = vec![0.0; 10];
        deposit(&mut load, 0.0, 1.0, 4.2, 0.2, 7.0);
        assert_eq!(load[4], 7.0);
        assert_eq!(total(&load), 7.0);
        let mut load = vec![0.0; 10];
        deposit(&mut load, 0.0, 1.0, 6.7, 0.0, 1.5);
        assert_eq!(load[7], 1.5);
    }

    #[test]
    fn band_clipped_at_profile_end_is_renormalised() {
        let mut load = vec![0.0; 10];
        // Half of the band hangs beyond the first element's outer edge at −0.5 mm.
        deposit(&mut load, 0.0, 1.0, -0.5, 3.0, 1.0);
        assert!((total(&load) - 1.0).abs() < 1e-14);
        // Renormalised shares keep their ratios: elements 0 and 1.
        let w0 = slice_weight(0.0, 1.0 / 3.0);
        let w1 = slice_weight(1.0 / 3.0, 2.0 / 3.0);
        assert!((load[0] / load[1] - w0 / w1).abs() < 1e-12);
        // Wholly beyond the end: all on the end element.
        let mut load = vec![0.0; 10];
        deposit(&mut load, 0.0, 1.0, 30.0, 2.0, 1.0);
        assert_eq!(load[9], 1.0);
    }

    #[test]
    fn deposits_accumulate_and_ignore_non_finite_input() {
        let mut load = vec![0.0; 30];
        deposit(&mut load, 0.0, 1.0, 10.0, 5.0, 1.0);
        deposit(&mut load, 0.0, 1.0, 12.5, 2.0, 0.5);
        assert!((total(&load) - 1.5).abs() < 1e-14);
        let before = load.clone();
        deposit(&mut load, 0.0, 1.0, f64::NAN, 5.0, 1.0);
        deposit(&mut load, 0.0, 1.0, 10.0, 5.0, f64::INFINITY);
        deposit(&mut load, 0.0, 0.0, 10.0, 5.0, 1.0);
        assert_eq!(load, before);
        deposit(&mut [], 0.0, 1.0, 10.0, 5.0, 1.0);
    }

    #[test]
    fn fine_grid_weights_approach_the_pressure_profile() {
        // On a 0.1 mm grid the element weight / dy tends to the lateral load density
        // ¾(1 − u²)/b at the element centre.
        let (b, dy) = (5.0, 0.1);
        let mut load = vec![0.0; 201];
        deposit(&mut load, -10.0, dy, 0.0, b, 1.0);
        for (i, &w) in load.iter().enumerate() {
            let y: f64 = -10.0 + i as f64 * dy;
            let u = y / b;
            let density = if u.abs() < 1.0 {
                0.75 * (1.0 - u * u) / b
            } else {
                0.0
            };
            if (u.abs() - 1.0).abs() > 0.03 {
                assert!(
                    (w / dy - density).abs() < 1e-3,
                    "y = {y}: {} vs {density}",
                    w / dy
                );
            }
        }
    }
}
