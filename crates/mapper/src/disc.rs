//! Probability content of a disc under an offset, correlated 2-D Gaussian: the integral of eq. 6,
//! m({H_k}) = ∬_{B^{r*}_{v0}} U_{v0,vk} dA = P(|X| <= r*) for X ~ N(μ, Σ), μ = p_k − p_0.
//!
//! # Method
//! The disc is centred at the origin, so rotating to the principal axes of Σ changes neither the
//! disc nor the probability: X' = Rᵀ X ~ N(μ', diag(σ₁², σ₂²)) with independent components and
//! σ₁ >= σ₂. Then
//!
//! ```text
//! P = ∫_{−r}^{r} φ_{σ₁}(x − μ'₁) · P(|Y| <= √(r² − x²)) dx,   Y ~ N(μ'₂, σ₂²),
//! ```
//!
//! the inner probability in closed form (erfc, evaluated on the tail side to avoid cancellation).
//! The outer integral is taken over the wider axis (so its density is the smoother factor), with the
//! substitution x = r sin t, which removes the square-root singularity at x = ±r, restricted to
//! μ'₁ ± 12 σ₁ (the mass outside is < 1e-32), split where the inner probability has a kink or step
//! (|μ'₂| = √(r² − x²)), and integrated by adaptive Gauss–Kronrod (7/15) with an absolute
//! tolerance of 1e-12; the overall accuracy, about 1e-10, is bounded by statrs' `erfc` (about
//! 5e-11 absolute).
//!
//! Degenerate covariances are exact limits: σ₂ = 0 makes the inner probability an indicator,
//! σ₁ = σ₂ = 0 makes P the indicator of |μ| <= r. Non-finite input gives 0, never NaN.

use statrs::function::erf::erfc;

/// P(|X| <= `radius`) for X ~ N(`mean`, `cov`) in the plane (eq. 6). `cov` must be symmetric
/// positive semi-definite (its off-diagonal entries are averaged; negative eigenvalues from
/// rounding are clamped to 0). The result is in [0, 1].
///
/// Invariant: in [0, 1] and never NaN for any input; non-decreasing in `radius`, → 1 as
/// `radius` → ∞; 1 − exp(−r²/2σ²) for a centred isotropic Gaussian; unchanged when the mean,
/// the covariance and the radius are rotated or scaled together (tested).
pub fn disc_probability(mean: [f64; 2], cov: [[f64; 2]; 2], radius: f64) -> f64 {
    let finite = mean.iter().all(|v| v.is_finite())
        && cov.iter().flatten().all(|v| v.is_finite())
        && radius.is_finite();
    if !finite || radius <= 0.0 {
        return 0.0;
    }
    let r = radius;
    // Principal axes of Σ.
    let a = cov[0][0];
    let b = 0.5 * (cov[0][1] + cov[1][0]);
    let c = cov[1][1];
    let half_tr = 0.5 * (a + c);
    let d = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let l1 = (half_tr + d).max(0.0);
    let l2 = (half_tr - d).max(0.0);
    let phi = 0.5 * (2.0 * b).atan2(a - c);
    let (s, co) = phi.sin_cos();
    let m1 = co * mean[0] + s * mean[1];
    let m2 = -s * mean[0] + co * mean[1];
    let s1 = l1.sqrt();
    let s2 = l2.sqrt();

    if s1 == 0.0 {
        return if m1 * m1 + m2 * m2 <= r * r { 1.0 } else { 0.0 };
    }

    // Outer range on x, clipped to where the density is non-negligible.
    let lo = (m1 - 12.0 * s1).max(-r);
    let hi = (m1 + 12.0 * s1).min(r);
    if lo >= hi {
        return 0.0;
    }
    let t_of = |x: f64| (x / r).clamp(-1.0, 1.0).asin();
    let (t_lo, t_hi) = (t_of(lo), t_of(hi));

    // Breakpoints: where √(r² − x²) = |μ'₂| the inner probability has its steepest change (a step
    // when σ₂ = 0).
    let mut cuts = vec![t_lo];
    if m2.abs() < r {
        let xb = (r * r - m2 * m2).sqrt();
        for x in [-xb, xb] {
            let t = t_of(x);
            if t > t_lo && t < t_hi {
                cuts.push(t);
            }
        }
    }
    cuts.push(t_hi);

    let inv_s1 = 1.0 / s1;
    let norm = inv_s1 / (2.0 * std::f64::consts::PI).sqrt();
    let integrand = |t: f64| {
        let (st, ct) = t.sin_cos();
        let x = r * st;
        let h = r * ct.max(0.0);
        let z = (x - m1) * inv_s1;
        let dens = norm * (-0.5 * z * z).exp();
        let inner = if s2 == 0.0 {
            if m2.abs() <= h {
                1.0
            } else {
                0.0
            }
        } else {
            normal_interval((-h - m2) / s2, (h - m2) / s2)
        };
        dens * inner * h
    };

    let mut total = 0.0;
    let mut budget = GK_BUDGET;
    for w in cuts.windows(2) {
        total += adaptive_gk(&integrand, w[0], w[1], 1e-12, 0, &mut budget);
    }
    if !total.is_finite() && r != 1.0 {
        // The density (up to 1/σ₁) times the chord (up to r*) overflowed: a σ₁ below ~1e-135 of
        // r*. The same probability in units of r* cannot overflow (the chord is at most 1). Only
        // inputs that gave NaN take this branch, so every other result is unchanged.
        let s = 1.0 / r;
        let s2 = s * s;
        return disc_probability(
            [mean[0] * s, mean[1] * s],
            [[a * s2, b * s2], [b * s2, c * s2]],
            1.0,
        );
    }
    total.clamp(0.0, 1.0)
}

/// P(lo <= Z <= hi) for a standard normal Z, computed on the tail side to avoid cancellation.
pub(crate) fn normal_interval(lo: f64, hi: f64) -> f64 {
    if hi <= lo {
        return 0.0;
    }
    let k = std::f64::consts::FRAC_1_SQRT_2;
    let p = if lo >= 0.0 {
        0.5 * (erfc(lo * k) - erfc(hi * k))
    } else if hi <= 0.0 {
        0.5 * (erfc(-hi * k) - erfc(-lo * k))
    } else {
        1.0 - 0.5 * erfc(hi * k) - 0.5 * erfc(-lo * k)
    };
    p.clamp(0.0, 1.0)
}

// Gauss–Kronrod 7/15 nodes and weights (QUADPACK qk15).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights at XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One Gauss–Kronrod 15-point estimate of ∫_a^b f and its difference from the embedded 7-point
/// Gauss rule.
fn gk15(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for j in 0..7 {
        let dx = h * XGK[j];
        let s = f(c - dx) + f(c + dx);
        k += WGK[j] * s;
        if j % 2 == 1 {
            g += WG[j / 2] * s;
        }
    }
    (k * h, (k - g).abs() * h)
}

/// The most Gauss–Kronrod panels one [`disc_probability`] may evaluate (15 points each). The
/// mapper's inputs need a few dozen; the budget only stops inputs whose rounding noise never
/// meets the tolerance (an integrand of ~1e100 next to a tolerance of 1e-12), which would
/// otherwise bisect every panel to depth 40: 2^40 panels, a hang.
pub(crate) const GK_BUDGET: u32 = 1 << 14;

/// Adaptive bisection on the Gauss–Kronrod error estimate, evaluating at most `budget` panels
/// (decremented; once spent, each panel's estimate is taken as it is).
pub(crate) fn adaptive_gk(
    f: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    tol: f64,
    depth: u32,
    budget: &mut u32,
) -> f64 {
    let (k, err) = gk15(f, a, b);
    *budget = budget.saturating_sub(1);
    // A non-finite estimate cannot improve by bisection (and NaN never meets the tolerance):
    // hand it back for the caller to deal with.
    if !k.is_finite()
        || err <= tol.max(1e-15 * k.abs())
        || depth >= 40
        || *budget < 2
        || b - a <= 1e-15 * (a.abs() + b.abs())
    {
        return k;
    }
    let m = 0.5 * (a + b);
    adaptive_gk(f, a, m, 0.5 * tol, depth + 1, budget)
        + adaptive_gk(f, m, b, 0.5 * tol, depth + 1, budget)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    #[test]
    fn a_noisy_integrand_spends_the_budget_and_stops() {
        // Rounding noise of a huge integrand never meets the tolerance: without the budget every
        // panel would be bisected to depth 40 (2^40 panels).
        let calls = std::cell::Cell::new(0u64);
        let noisy = |x: f64| {
            calls.set(calls.get() + 1);
            1e100 * (1.0 + f64::from((x.to_bits() % 7) as u32) * 1e-12)
        };
        let mut budget = GK_BUDGET;
        let v = adaptive_gk(&noisy, 0.0, 1.0, 1e-12, 0, &mut budget);
        assert!((v / 1e100 - 1.0).abs() < 1e-11, "{v}");
        assert_eq!(budget, 0);
        // Each panel is 15 points; a spent budget still finishes the pending right halves.
        assert!(
            calls.get() <= 15 * u64::from(GK_BUDGET + 41),
            "{} calls",
            calls.get()
        );
    }

    #[test]
    fn a_tiny_spread_on_the_disc_edge_is_about_one_half() {
        // σ = 1 µm centred on the edge of a 0.3 m disc: bisection near the edge never met the
        // tolerance and took hours before the panel budget.
        let p = disc_probability([0.0, 0.3], [[1e-12, 0.0], [0.0, 1e-12]], 0.3);
        assert!((p - 0.5).abs() < 1e-5, "{p}");
    }

    #[test]
    fn quadrature_weights_and_a_known_integral() {
        let sum: f64 = 2.0 * WGK[..7].iter().sum::<f64>() + WGK[7];
        assert!((sum - 2.0).abs() < 1e-15);
        let gsum: f64 = 2.0 * WG[..3].iter().sum::<f64>() + WG[3];
        assert!((gsum - 2.0).abs() < 1e-15);
        let v = adaptive_gk(
            &|x: f64| x.cos(),
            0.0,
            std::f64::consts::PI / 2.0,
            1e-14,
            0,
            &mut { GK_BUDGET },
        );
        assert!((v - 1.0).abs() < 1e-14);
        let v = adaptive_gk(
            &|x: f64| (1.0 - x * x).max(0.0).sqrt(),
            -1.0,
            1.0,
            1e-12,
            0,
            &mut { GK_BUDGET },
        );
        assert!((v - std::f64::consts::PI / 2.0).abs() < 1e-9);
    }

    #[test]
    fn centred_isotropic_matches_rayleigh() {
        for (sigma, r) in [(1.0, 1.0), (0.3, 0.5), (2.0, 0.1), (0.05, 0.5), (1.0, 4.0)] {
            let p = disc_probability([0.0, 0.0], [[sigma * sigma, 0.0], [0.0, sigma * sigma]], r);
            let exact = -(-(r * r) / (2.0 * sigma * sigma)).exp_m1();
            assert!((p - exact).abs() < 1e-10, "σ={sigma} r={r}: {p} vs {exact}");
        }
    }

    #[test]
    fn rotation_invariance() {
        // The same ellipse and offset, rotated by 30°, gives the same probability.
        let cov = [[0.5, 0.0], [0.0, 0.02]];
        let mean = [0.3, 0.1];
        let p0 = disc_probability(mean, cov, 0.6);
        let (s, c) = 30f64.to_radians().sin_cos();
        let rot = |v: [f64; 2]| [c * v[0] - s * v[1], s * v[0] + c * v[1]];
        let m2 = rot(mean);
        // R Σ Rᵀ
        let a = c * c * 0.5 + s * s * 0.02;
        let d = s * s * 0.5 + c * c * 0.02;
        let b = c * s * (0.5 - 0.02);
        let p1 = disc_probability(m2, [[a, b], [b, d]], 0.6);
        assert!((p0 - p1).abs() < 1e-10, "{p0} vs {p1}");
    }

    #[test]
    fn degenerate_covariances_are_exact_limits() {
        // σ₂ = 0: a 1-D Gaussian along x with y fixed at 0.3, disc radius 0.5: |x| <= 0.4.
        let p = disc_probability([0.1, 0.3], [[0.04, 0.0], [0.0, 0.0]], 0.5);
        let exact = normal_interval((-0.4 - 0.1) / 0.2, (0.4 - 0.1) / 0.2);
        assert!((p - exact).abs() < 1e-10, "{p} vs {exact}");
        // Zero covariance: indicator.
        assert_eq!(disc_probability([0.3, 0.3], [[0.0; 2]; 2], 0.5), 1.0);
        assert_eq!(disc_probability([0.4, 0.4], [[0.0; 2]; 2], 0.5), 0.0);
        // Tiny covariance far away: 0, not NaN.
        assert_eq!(
            disc_probability([3.0, 0.0], [[1e-20, 0.0], [0.0, 1e-20]], 0.5),
            0.0
        );
        assert_eq!(
            disc_probability([f64::NAN, 0.0], [[1.0, 0.0], [0.0, 1.0]], 0.5),
            0.0
        );
    }

    #[test]
    fn matches_monte_carlo_for_offset_correlated_gaussians() {
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0006);
        let cases = [
            ([0.2, -0.1], [[0.09, 0.04], [0.04, 0.05]], 0.5),
            ([0.6, 0.4], [[0.25, -0.1], [-0.1, 0.16]], 0.5),
            ([0.0, 0.05], [[0.01, 0.0], [0.0, 0.0004]], 0.1),
            ([1.5, 0.0], [[1.0, 0.9], [0.9, 1.0]], 1.0),
        ];
        let n = 200_000;
        for (mean, cov, r) in cases {
            let p = disc_probability(mean, cov, r);
            // Cholesky of Σ.
            let l00 = cov[0][0].sqrt();
            let l10 = cov[1][0] / l00;
            let l11 = (cov[1][1] - l10 * l10).sqrt();
            let mut hits = 0u32;
            for _ in 0..n {
                let z0: f64 = rng.sample(StandardNormal);
                let z1: f64 = rng.sample(StandardNormal);
                let x = mean[0] + l00 * z0;
                let y = mean[1] + l10 * z0 + l11 * z1;
                if x * x + y * y <= r * r {
                    hits += 1;
                }
            }
            let mc = f64::from(hits) / n as f64;
            let se = (mc * (1.0 - mc) / n as f64).sqrt().max(1e-6);
            assert!(
                (p - mc).abs() < 4.5 * se,
                "mean {mean:?} cov {cov:?} r {r}: quadrature {p}, Monte Carlo {mc} ± {se}"
            );
        }
    }

    #[test]
    fn normal_interval_tails_are_accurate() {
        // P(8 <= Z <= 9) ≈ 6.2198e-16, lost entirely by 1 − Φ differences.
        let p = normal_interval(8.0, 9.0);
        assert!((p - 6.219_831_985_865_866e-16).abs() < 1e-25, "{p}");
        // statrs' erfc is accurate to about 5e-11 absolute, which bounds everything here.
        assert!((normal_interval(-1.0, 1.0) - 0.682_689_492_137_085_9).abs() < 1e-10);
    }
}
