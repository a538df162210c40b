//! Numerical invariants of the mapper outside the Dempster-Shafer engine (which has its own,
//! `dempster_props.rs`): odometry propagation (Sec. III-A), the region test and its χ²₂ quantile,
//! eq. 6's disc probability against independent computations, eqs. 7–8, the normalisation of the
//! Φ's, Algorithm 1 on the normalised output of arbitrary supports, and the self-similarity
//! entropies. Case counts are modest so that the file runs in seconds in a debug build.

use cornerbot_mapper as mapper;
use hal::CornerKind;
use mapper::bpa::compute_bpa;
use mapper::disc::disc_probability;
use mapper::evidence::{chi2_upper_tail, goodness_of_fit, normalise};
use mapper::hypothesis::{chi2_2dof_quantile, mahalanobis2, start_in_region};
use mapper::similarity::self_similarity;
use mapper::{ChiSquareDof, EtaWeighting, Mass, OdometryModel, PoseEstimate};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

// ---------------------------------------------------------------------------------------------
// Odometry propagation
// ---------------------------------------------------------------------------------------------

fn model_strategy() -> impl Strategy<Value = OdometryModel> {
    (
        0.0f64..0.3,
        0.0f64..0.3,
        prop_oneof![Just(0.0), 0.0f64..0.05],
        prop_oneof![Just(0.0), 0.0f64..0.05],
        prop_oneof![Just(None), (0.0f64..0.1).prop_map(Some)],
    )
        .prop_map(|(sl, st, lf, tf, te)| OdometryModel {
            sigma_length: sl,
            sigma_turn: st,
            sigma_length_floor: lf,
            sigma_turn_floor: tf,
            sigma_turn_floor_exterior: te,
        })
}

fn path_strategy() -> impl Strategy<Value = Vec<(f64, f64, bool)>> {
    proptest::collection::vec(
        (
            prop_oneof![4 => 0.05f64..20.0, 1 => 1e-6f64..0.05],
            prop_oneof![
                2 => Just(FRAC_PI_2),
                2 => Just(-FRAC_PI_2),
                1 => Just(PI),
                1 => Just(0.0),
                4 => -PI..PI
            ],
            any::<bool>(),
        ),
        1..24,
    )
}

fn kind(interior: bool) -> CornerKind {
    if interior {
        CornerKind::Interior
    } else {
        CornerKind::Exterior
    }
}

/// Positive semi-definite by Sylvester's criterion on every principal minor, each allowed a
/// rounding error relative to the product of its diagonal entries (scale-free per axis, so a
/// nearly singular Σ with variances of 1e-44 … 1e-7 is judged fairly).
fn is_psd(c: &[[f64; 3]; 3]) -> bool {
    let tol = 1e-9;
    let diag_ok = (0..3).all(|i| c[i][i] >= 0.0);
    let minors_ok = [(0, 1), (0, 2), (1, 2)]
        .iter()
        .all(|&(i, j)| c[i][i] * c[j][j] - c[i][j] * c[j][i] >= -tol * c[i][i] * c[j][j]);
    let det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1])
        - c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0])
        + c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0]);
    diag_ok && minors_ok && det >= -tol * c[0][0] * c[1][1] * c[2][2] - 1e-300
}

fn trace(c: &[[f64; 3]; 3]) -> f64 {
    c[0][0] + c[1][1] + c[2][2]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Σ stays exactly symmetric and positive semi-definite along any path; the heading variance
    /// grows by exactly σ_θ² per corner (Σ_i − F Σ_{i−1} Fᵀ = G Q Gᵀ ⪰ 0).
    #[test]
    fn covariance_stays_symmetric_psd_and_heading_variance_grows(
        model in model_strategy(), path in path_strategy()
    ) {
        let mut p = PoseEstimate::origin();
        for &(len, turn, interior) in &path {
            let q = p.propagate_at(len, turn, kind(interior), &model);
            let c = q.covariance;
            for (r, row) in c.iter().enumerate() {
                for (k, v) in row.iter().enumerate() {
                    prop_assert!(v.is_finite());
                    prop_assert_eq!(v.to_bits(), c[k][r].to_bits());
                }
            }
            // (The 2×2 position block that eq. 6 and the region test use is one of the minors.)
            prop_assert!(is_psd(&c), "{:?}", c);
            let st = model.turn_sigma_at(turn, kind(interior));
            let grew = c[2][2] - p.covariance[2][2];
            prop_assert!((grew - st * st).abs() <= 1e-12 * c[2][2].max(1e-300), "{} vs {}", grew, st * st);
            prop_assert!(q.mean.iter().all(|v| v.is_finite()));
            prop_assert!(q.mean[2] > -PI && q.mean[2] <= PI);
            p = q;
        }
    }

    /// Splitting an edge at a straight-through corner (turn 0, no floors) leaves the mean where it
    /// was and removes exactly 2 σ_ℓ² ℓ₁ ℓ₂ of along-track variance: with σ proportional to the
    /// length the errors of the two halves are independent, so the split path is more certain,
    /// and v_0 is never closer (in d²) to the split path's end. With no length noise the
    /// covariance is unchanged.
    #[test]
    fn splitting_an_edge_is_exact_up_to_the_proportional_length_term(
        prefix in path_strategy(), l1 in 0.01f64..10.0, l2 in 0.01f64..10.0,
        s in 0.0f64..0.3, st in 0.0f64..0.3,
    ) {
        let model = OdometryModel { sigma_length: s, sigma_turn: st, ..OdometryModel::paper(0.0) };
        let mut p = PoseEstimate::origin();
        for &(len, turn, interior) in &prefix {
            p = p.propagate_at(len, turn, kind(interior), &model);
        }
        let whole = p.propagate(l1 + l2, 0.0, &model);
        let split = p.propagate(l1, 0.0, &model).propagate(l2, 0.0, &model);
        let scale = 1.0 + whole.mean[0].abs() + whole.mean[1].abs();
        for k in 0..3 {
            prop_assert!((whole.mean[k] - split.mean[k]).abs() < 1e-12 * scale);
        }
        let (sn, cs) = p.mean[2].sin_cos();
        let d = [cs, sn, 0.0];
        let extra = 2.0 * s * s * l1 * l2;
        let cscale = trace(&whole.covariance).max(1e-300);
        for r in 0..3 {
            for k in 0..3 {
                let want = whole.covariance[r][k] - extra * d[r] * d[k];
                prop_assert!((split.covariance[r][k] - want).abs() <= 1e-10 * cscale,
                    "[{}][{}]: {} vs {}", r, k, split.covariance[r][k], want);
            }
        }
        let dw = start_in_region(&whole, 0.99).mahalanobis2;
        let ds = start_in_region(&split, 0.99).mahalanobis2;
        prop_assert!(ds >= dw * (1.0 - 1e-9) - 1e-9, "{} < {}", ds, dw);
        // No length noise: the covariance does not depend on the split at all.
        let m0 = OdometryModel { sigma_length: 0.0, ..model };
        let w0 = p.propagate(l1 + l2, 0.0, &m0);
        let s0 = p.propagate(l1, 0.0, &m0).propagate(l2, 0.0, &m0);
        for r in 0..3 {
            for k in 0..3 {
                prop_assert!((w0.covariance[r][k] - s0.covariance[r][k]).abs() <= 1e-10 * cscale);
            }
        }
    }
}

/// The first-order model does NOT make the trace of Σ monotone: after a U-turn the heading error
/// of the way out cancels part of the lateral error on the way back. (`odometry.rs` used to
/// claim "the trace of Σ never decreases", which held on the square it was tested on only.)
#[test]
fn a_u_turn_can_shrink_the_covariance() {
    let m = OdometryModel::paper(10.0);
    let a = PoseEstimate::origin().propagate(1.0, PI, &m);
    let b = a.propagate(10.0, PI, &m);
    let c = b.propagate(5.0, 0.0, &m);
    let (tb, tc) = (trace(&b.covariance), trace(&c.covariance));
    assert!(tc < 0.6 * tb, "trace {tb} -> {tc}");
    // The heading variance still never decreases, and Σ stays PSD.
    assert!(c.covariance[2][2] >= b.covariance[2][2]);
    assert!(is_psd(&c.covariance));
    // The same happens on rectilinear paths (±90° only): out 10 m, two left turns 1 m apart,
    // back 5 m.
    let r = PoseEstimate::origin()
        .propagate(1.0, FRAC_PI_2, &m)
        .propagate(10.0, FRAC_PI_2, &m)
        .propagate(1.0, FRAC_PI_2, &m);
    let back = r.propagate(5.0, FRAC_PI_2, &m);
    let (pr, pb) = (
        r.covariance[0][0] + r.covariance[1][1],
        back.covariance[0][0] + back.covariance[1][1],
    );
    assert!(pb < pr, "position variance {pr} -> {pb}");
}

// ---------------------------------------------------------------------------------------------
// The region test (Sec. III-A)
// ---------------------------------------------------------------------------------------------

fn spd_strategy() -> impl Strategy<Value = [[f64; 2]; 2]> {
    (1e-4f64..10.0, 1e-4f64..1.0, -PI..PI).prop_map(|(s1, ratio, phi)| {
        let s2 = s1 * ratio;
        let (s, c) = phi.sin_cos();
        let a = c * c * s1 * s1 + s * s * s2 * s2;
        let d = s * s * s1 * s1 + c * c * s2 * s2;
        let b = c * s * (s1 * s1 - s2 * s2);
        [[a, b], [b, d]]
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// χ²₂(α) is the α-quantile: P(χ²₂ > χ²₂(α)) = 1 − α, increasing in α.
    #[test]
    fn chi2_quantile_inverts_the_tail(a in 1e-9f64..0.999_999, b in 1e-9f64..0.999_999) {
        let q = chi2_2dof_quantile(a);
        prop_assert!(q >= 0.0 && q.is_finite());
        prop_assert!((chi2_upper_tail(2.0, q) - (1.0 - a)).abs() < 1e-9);
        if a < b {
            prop_assert!(chi2_2dof_quantile(b) > q);
        }
    }

    /// d² >= 0, 0 at the mean, quadratic in the offset, inversely proportional to the scale of
    /// Σ, invariant under rotating offset and Σ together; the region test is d² <= χ²₂(α).
    #[test]
    fn mahalanobis_is_a_quadratic_form(
        cov in spd_strategy(), dx in -10.0f64..10.0, dy in -10.0f64..10.0,
        k in 0.1f64..10.0, rot in -PI..PI, alpha in 0.5f64..0.999,
    ) {
        let d2 = mahalanobis2([dx, dy], cov);
        prop_assert!(d2 >= 0.0 && !d2.is_nan());
        prop_assert_eq!(mahalanobis2([0.0, 0.0], cov), 0.0);
        let tol = |v: f64| 1e-7 * v.abs() + 1e-9;
        prop_assert!((mahalanobis2([k * dx, k * dy], cov) - k * k * d2).abs() <= tol(k * k * d2));
        let scaled = [[k * cov[0][0], k * cov[0][1]], [k * cov[1][0], k * cov[1][1]]];
        prop_assert!((mahalanobis2([dx, dy], scaled) - d2 / k).abs() <= tol(d2 / k));
        let (s, c) = rot.sin_cos();
        let r = [[c, -s], [s, c]];
        let mut rc = [[0.0; 2]; 2];
        for (i, row) in rc.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..2).flat_map(|a| (0..2).map(move |b| (a, b)))
                    .map(|(a, b)| r[i][a] * cov[a][b] * r[j][b]).sum();
            }
        }
        let rd = [c * dx - s * dy, s * dx + c * dy];
        prop_assert!((mahalanobis2(rd, rc) - d2).abs() <= 1e-6 * d2 + 1e-9,
            "{} vs {}", mahalanobis2(rd, rc), d2);
        let pose = PoseEstimate {
            mean: [-dx, -dy, 0.0],
            covariance: [[cov[0][0], cov[0][1], 0.0], [cov[1][0], cov[1][1], 0.0], [0.0, 0.0, 0.0]],
        };
        let t = start_in_region(&pose, alpha);
        prop_assert_eq!(t.mahalanobis2, d2);
        prop_assert_eq!(t.inside, d2 <= chi2_2dof_quantile(alpha));
    }
}

// ---------------------------------------------------------------------------------------------
// Eq. 6: P(|X| <= r*) for X ~ N(μ, Σ)
// ---------------------------------------------------------------------------------------------

/// P(|X| <= r) for X ~ N(μ, σ² I): the non-central χ²₂ CDF as a Poisson mixture of central ones,
/// P = Σ_k Pois(k; λ/2) · P(χ²_{2k+2} <= x), λ = |μ|²/σ², x = r²/σ², with
/// P(χ²_{2m} <= x) = 1 − e^{−x/2} Σ_{j<m} (x/2)^j / j!. Independent of `disc` (no erfc, no
/// quadrature); accurate to ~1e-15 for λ/2, x/2 <= 200.
fn isotropic_reference(mu: [f64; 2], sigma: f64, r: f64) -> f64 {
    let h = 0.5 * (mu[0] * mu[0] + mu[1] * mu[1]) / (sigma * sigma);
    let y = 0.5 * r * r / (sigma * sigma);
    let mut total = 0.0;
    // S_m = e^{−y} Σ_{j<m} y^j/j!, built term by term (in logs: no overflow).
    let mut s = 0.0;
    for k in 0..2000u32 {
        let j = f64::from(k);
        let ln_term = -y + j * y.ln() - ln_factorial(k);
        s += if y > 0.0 {
            ln_term.exp()
        } else if k == 0 {
            1.0
        } else {
            0.0
        };
        let ln_w = -h + if h > 0.0 { j * h.ln() } else { 0.0 } - ln_factorial(k);
        let w = if h > 0.0 {
            ln_w.exp()
        } else if k == 0 {
            1.0
        } else {
            0.0
        };
        total += w * (1.0 - s.min(1.0));
        if j > h + 40.0 * h.sqrt() + 50.0 {
            break;
        }
    }
    total
}

fn ln_factorial(k: u32) -> f64 {
    (1..=k).map(|i| f64::from(i).ln()).sum()
}

/// One reference case: (μ, Σ, r*, P).
type Eq6Case = ([f64; 2], [[f64; 2]; 2], f64, f64);

// Reference values from `tests/data/eq6_reference.py` (mpmath, 40 digits; polar coordinates
// about the disc's centre, the radial integral in closed form, tanh-sinh in angle).
include!("data/eq6_reference.rs");

#[test]
fn disc_probability_matches_an_independent_reference() {
    let mut worst = (0.0f64, 0usize);
    let mut worst_rel = (0.0f64, 0usize);
    for (i, &(mean, cov, r, want)) in EQ6_REFERENCE.iter().enumerate() {
        let got = disc_probability(mean, cov, r);
        let err = (got - want).abs();
        if err > worst.0 {
            worst = (err, i);
        }
        if want >= 1e-8 && err / want > worst_rel.0 {
            worst_rel = (err / want, i);
        }
    }
    println!(
        "eq. 6 vs mpmath over {} cases: worst absolute error {:.3e} (case {}), worst relative {:.3e} where P >= 1e-8 (case {})",
        EQ6_REFERENCE.len(),
        worst.0,
        worst.1,
        worst_rel.0,
        worst_rel.1
    );
    // The module header promises about 1e-10 (bounded by statrs' erfc).
    assert!(worst.0 < 2e-10, "worst absolute error {worst:?}");
}

/// A σ below ~1e-135 of r* overflowed density × chord: NaN (found by `disc_probability_never_nan`),
/// or, when the angular interval did not underflow to zero width, a NaN error estimate that
/// bisection never met, 2^40 evaluations (a hang). Both are a point mass inside the disc.
#[test]
fn a_tiny_spread_under_a_huge_radius_is_a_point_mass() {
    assert_eq!(
        disc_probability([0.0, 0.0], [[0.0, 0.0], [0.0, 3.6e-270]], 9e197),
        1.0
    );
    assert_eq!(
        disc_probability([0.0, 0.0], [[1e-320, 0.0], [0.0, 1e-320]], 1e150),
        1.0
    );
    assert_eq!(
        disc_probability([2e150, 0.0], [[1e-320, 0.0], [0.0, 1e-320]], 1e150),
        0.0
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Isotropic Gaussians, centred or offset, against the Poisson-mixture series.
    #[test]
    fn disc_probability_of_isotropic_gaussians(
        sigma in 0.02f64..3.0, r in 0.01f64..3.0, d in 0.0f64..3.0, a in -PI..PI, centred in any::<bool>()
    ) {
        let d = if centred { 0.0 } else { d };
        let mu = [d * a.cos(), d * a.sin()];
        let s2 = sigma * sigma;
        let got = disc_probability(mu, [[s2, 0.0], [0.0, s2]], r);
        let want = isotropic_reference(mu, sigma, r);
        prop_assert!((got - want).abs() < 2e-10, "μ {:?} σ {} r {}: {} vs {}", mu, sigma, r, got, want);
        if centred {
            let rayleigh = -(-(r * r) / (2.0 * s2)).exp_m1();
            prop_assert!((got - rayleigh).abs() < 2e-10, "{} vs {}", got, rayleigh);
        }
    }

    /// In [0, 1]; non-decreasing in r*; → 1 as r* → ∞; unchanged when μ, Σ, r* are scaled
    /// together or rotated together.
    #[test]
    fn disc_probability_is_a_probability_monotone_in_the_radius(
        cov in spd_strategy(), mx in -5.0f64..5.0, my in -5.0f64..5.0,
        r in 1e-3f64..5.0, dr in 0.0f64..2.0, k in 0.1f64..10.0, rot in -PI..PI,
    ) {
        let p = disc_probability([mx, my], cov, r);
        prop_assert!((0.0..=1.0).contains(&p));
        let q = disc_probability([mx, my], cov, r + dr);
        prop_assert!(q >= p - 1e-10, "r {} -> {}: {} -> {}", r, r + dr, p, q);
        let far = (mx * mx + my * my).sqrt() + 40.0 * (cov[0][0] + cov[1][1]).sqrt();
        prop_assert!(disc_probability([mx, my], cov, far) > 1.0 - 1e-12);
        let scaled = [[k * k * cov[0][0], k * k * cov[0][1]], [k * k * cov[1][0], k * k * cov[1][1]]];
        let ps = disc_probability([k * mx, k * my], scaled, k * r);
        prop_assert!((ps - p).abs() < 1e-9, "scaled by {}: {} vs {}", k, ps, p);
        let (s, c) = rot.sin_cos();
        let a = c * c * cov[0][0] - 2.0 * c * s * cov[0][1] + s * s * cov[1][1];
        let dd = s * s * cov[0][0] + 2.0 * c * s * cov[0][1] + c * c * cov[1][1];
        let b = c * s * (cov[0][0] - cov[1][1]) + (c * c - s * s) * cov[0][1];
        let pr = disc_probability([c * mx - s * my, s * mx + c * my], [[a, b], [b, dd]], r);
        prop_assert!((pr - p).abs() < 1e-9, "rotated by {}: {} vs {}", rot, pr, p);
    }

    /// Any input at all, however absurd: a number in [0, 1], never NaN, never a panic.
    #[test]
    fn disc_probability_never_nan(
        v in proptest::collection::vec(prop_oneof![
            any::<f64>(), -1e3f64..1e3, Just(0.0), Just(f64::MIN_POSITIVE), Just(5e-324)
        ], 6)
    ) {
        let p = disc_probability([v[0], v[1]], [[v[2].abs(), v[3]], [v[3], v[4].abs()]], v[5]);
        prop_assert!((0.0..=1.0).contains(&p), "{:?} -> {}", v, p);
        let p = disc_probability([v[0], v[1]], [[v[2], v[3]], [v[4], v[5]]], v[1]);
        prop_assert!((0.0..=1.0).contains(&p), "{:?} -> {}", v, p);
    }
}

// ---------------------------------------------------------------------------------------------
// Eqs. 7–8 and the normalisation
// ---------------------------------------------------------------------------------------------

/// P(χ²_{2m} > x) = e^{−x/2} Σ_{j<m} (x/2)^j / j! (independent of statrs).
fn chi2_even_tail(m: u32, x: f64) -> f64 {
    let y = 0.5 * x;
    (0..m)
        .map(|j| (-y + f64::from(j) * y.ln() - ln_factorial(j)).exp())
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// statrs' χ² tail against the closed form for even degrees of freedom; decreasing in x,
    /// increasing in k.
    #[test]
    fn chi2_tail_matches_the_closed_form(m in 1u32..12, x in 1e-6f64..80.0, dx in 0.0f64..5.0) {
        let k = f64::from(2 * m);
        let got = chi2_upper_tail(k, x);
        let want = chi2_even_tail(m, x);
        prop_assert!((got - want).abs() < 1e-9, "k {} x {}: {} vs {}", k, x, got, want);
        prop_assert!(chi2_upper_tail(k, x + dx) <= got + 1e-15);
        prop_assert!(chi2_upper_tail(k + 1.0, x) >= got - 1e-15);
        // One degree of freedom: erfc(√(x/2)) = P(|Z| > √x) = 2 P(χ²_2 ... ) has no closed form
        // without erfc; just bound it.
        let one = chi2_upper_tail(1.0, x);
        prop_assert!((0.0..=1.0).contains(&one));
    }

    /// Eq. 7's z² is >= 0 (never NaN) and eq. 8's Φ is in [0, 1] for any lengths at all.
    #[test]
    fn fit_is_finite_for_any_lengths(
        lengths in proptest::collection::vec(prop_oneof![
            4 => 1e-3f64..100.0, 1 => any::<f64>(), 1 => Just(f64::INFINITY),
            1 => Just(f64::NAN), 1 => Just(5e-324), 1 => Just(1.7e308)
        ], 0..6),
        model in model_strategy(),
    ) {
        for dof in [ChiSquareDof::N, ChiSquareDof::NMinusOne] {
            let f = goodness_of_fit(&lengths, &model, dof);
            prop_assert!(f.z2 >= 0.0, "{:?}: z² = {}", lengths, f.z2);
            prop_assert!((0.0..=1.0).contains(&f.phi), "{:?}: Φ = {}", lengths, f.phi);
        }
    }

    /// The normalisation of any raw Φ's (NaN, negative, > 1, infinite, denormal, ties) is a
    /// probability vector, and Algorithm 1 turns it into a valid b.p.a. that the engine accepts.
    #[test]
    fn normalised_arbitrary_phi_gives_a_valid_bpa(
        raw in proptest::collection::vec(prop_oneof![
            3 => 0.0f64..=1.0, 1 => Just(0.0), 1 => Just(0.5), 1 => Just(1.0),
            1 => Just(5e-324), 1 => Just(f64::MIN_POSITIVE), 1 => 0.0f64..1e-300,
            1 => any::<f64>(), 1 => Just(f64::NAN), 1 => Just(f64::NEG_INFINITY)
        ], 0..9),
        renorm in any::<bool>(),
    ) {
        let n = normalise(&raw);
        prop_assert_eq!(n.phi.len(), raw.len() + 1);
        prop_assert!((0.0..=1.0).contains(&n.phi0_raw));
        prop_assert!(n.phi.iter().all(|p| (0.0..=1.0).contains(p)), "{:?}", n.phi);
        let s: f64 = n.phi.iter().sum();
        prop_assert!((s - 1.0).abs() < 1e-12, "sum {}", s);
        let w = if renorm { EtaWeighting::Renormalised } else { EtaWeighting::Paper };
        let m = compute_bpa(&n.phi, w);
        prop_assert_eq!(m[0], 0.0);
        prop_assert!(m.iter().all(|x| x.is_finite() && *x >= 0.0), "{:?} -> {:?}", n.phi, m);
        let total: f64 = m.iter().sum();
        prop_assert!((total - 1.0).abs() < 1e-12, "{:?}: total {}", n.phi, total);
        prop_assert!(Mass::from_dense(n.phi.len(), m).is_ok());
    }
}

// ---------------------------------------------------------------------------------------------
// Self-similarity (Sec. V-A)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Every entropy is >= 0 and <= log₂ of the number of possible outcomes and of the number of
    /// samples; the total is the sum of its parts; the unigram measures ignore the order.
    #[test]
    fn entropies_are_bounded(
        kinds in proptest::collection::vec(any::<bool>(), 0..40),
        lengths in proptest::collection::vec(prop_oneof![
            6 => 0.01f64..50.0, 1 => any::<f64>(), 1 => Just(f64::NAN), 1 => Just(0.0)
        ], 0..40),
        s in 0.0f64..0.5,
    ) {
        let kinds: Vec<CornerKind> = kinds.into_iter().map(kind).collect();
        let model = OdometryModel::paper(100.0 * s);
        let e = self_similarity(&kinds, &lengths, &model);
        let n = kinds.len() as f64;
        let bound = |outcomes: f64, samples: f64| outcomes.min(samples.max(1.0)).log2() + 1e-12;
        for (h, outcomes, samples) in [
            (e.structure_bits, 2.0, n),
            (e.structure_bigram_bits, 4.0, n - 1.0),
            (e.structure_trigram_bits, 8.0, n - 2.0),
        ] {
            prop_assert!(h >= 0.0 && h <= bound(outcomes, samples), "{} of {} outcomes, {} samples", h, outcomes, samples);
        }
        let counted = lengths.iter().filter(|l| l.is_finite() && **l > 0.0).count() as f64;
        prop_assert!(e.length_bits >= 0.0 && e.length_bits <= bound(f64::INFINITY, counted));
        prop_assert_eq!(e.total_bits, e.structure_bits + e.length_bits);
        prop_assert_eq!(e.vertices, kinds.len());
        let mut rk = kinds.clone();
        rk.reverse();
        let mut rl = lengths.clone();
        rl.reverse();
        let r = self_similarity(&rk, &rl, &model);
        prop_assert!((r.structure_bits - e.structure_bits).abs() < 1e-12);
        prop_assert!((r.length_bits - e.length_bits).abs() < 1e-12);
    }
}
