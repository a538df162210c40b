//! Property tests of the Dempster-Shafer engine (`mapper::dempster`): the b.p.a. invariants,
//! Bel <= Pl, the algebra of Dempster's rule (eq. 3), eq. 5 expansion, conditioning and merge,
//! and agreement of the dense and pairwise combination paths. Tolerance 1e-9 throughout.

use cornerbot_mapper::dempster::{
    mobius_superset, zeta_superset, DsError, Mass, Path, Set, MAX_FRAME,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOL: f64 = 1e-9;

/// Raw focal elements for a frame of size `n`: 1..=max_focal random non-empty sets, positive
/// weights, normalised. Θ is included with probability 1/2 (without it conflicts are common).
fn focal_for(n: usize, max_focal: usize) -> impl Strategy<Value = Vec<(Set, f64)>> {
    let theta: Set = (1 << n) - 1;
    (
        prop::collection::vec((1..=theta, 0.01f64..1.0), 1..=max_focal),
        any::<bool>(),
        0.01f64..1.0,
    )
        .prop_map(move |(mut f, with_theta, w)| {
            if with_theta {
                f.push((theta, w));
            }
            let s: f64 = f.iter().map(|x| x.1).sum();
            f.into_iter().map(|(a, m)| (a, m / s)).collect()
        })
}

/// A dense random mass: every non-empty subset gets weight with probability ~3/4.
fn dense_for(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(prop_oneof![1 => Just(0.0), 3 => 0.0f64..1.0], 1 << n).prop_map(
        |mut v| {
            v[0] = 0.0;
            let last = v.len() - 1;
            v[last] += 0.01; // Θ always focal: never all zero, never total conflict
            let s: f64 = v.iter().sum();
            v.iter_mut().for_each(|x| *x /= s);
            v
        },
    )
}

/// A mass over frame `n`, sparse-ish or dense.
fn mass_for(n: usize) -> impl Strategy<Value = Mass> {
    prop_oneof![
        focal_for(n, 10).prop_map(move |f| Mass::from_focal(n, f).expect("valid")),
        dense_for(n).prop_map(move |v| Mass::from_dense(n, v).expect("valid")),
    ]
}

fn frame_and_masses(k: usize, max_n: usize) -> impl Strategy<Value = (usize, Vec<Mass>)> {
    frames_and_masses(1, k, max_n)
}

fn frames_and_masses(
    min_n: usize,
    k: usize,
    max_n: usize,
) -> impl Strategy<Value = (usize, Vec<Mass>)> {
    (min_n..=max_n).prop_flat_map(move |n| (Just(n), prop::collection::vec(mass_for(n), k)))
}

/// The invariants of a b.p.a.
fn assert_valid(m: &Mass) -> Result<(), TestCaseError> {
    let theta = m.theta();
    prop_assert!(m.frame_size() >= 1 && m.frame_size() <= MAX_FRAME);
    prop_assert_eq!(m.mass(0), 0.0);
    let focal = m.focal();
    prop_assert_eq!(focal.len(), m.focal_count());
    let mut sum = 0.0;
    for w in focal.windows(2) {
        prop_assert!(w[0].0 < w[1].0, "focal elements not sorted");
    }
    for &(a, x) in &focal {
        prop_assert!(a != 0 && a & !theta == 0, "set {a:#b} outside Θ");
        prop_assert!(x > 0.0 && x.is_finite(), "mass {x} on {a:#b}");
        prop_assert_eq!(m.mass(a), x);
        sum += x;
    }
    prop_assert!((sum - 1.0).abs() <= TOL, "masses sum to {sum}");
    prop_assert!((m.total() - 1.0).abs() <= TOL);
    Ok(())
}

fn assert_close(a: &Mass, b: &Mass, what: &str) -> Result<(), TestCaseError> {
    let d = a.max_abs_diff(b).expect("same frame");
    prop_assert!(d <= TOL, "{what}: max |Δm| = {d:e}");
    Ok(())
}

/// Literal eq. 3 over all pairs of subsets, O(4^n): the independent reference.
fn naive_combine(a: &Mass, b: &Mass) -> Option<(Vec<f64>, f64)> {
    let (u, v) = (a.to_dense(), b.to_dense());
    let mut out = vec![0.0; u.len()];
    for (x, &p) in u.iter().enumerate() {
        for (y, &q) in v.iter().enumerate() {
            out[x & y] += p * q;
        }
    }
    let k = out[0];
    out[0] = 0.0;
    let norm: f64 = out.iter().sum();
    if norm <= 1e-12 {
        return None;
    }
    Some((out.iter().map(|x| x / norm).collect(), k))
}

/// Inserts bit `e` (value `bit`) into `a`, shifting bits >= e up: inverse of removing bit e.
fn insert_bit(a: Set, e: usize, bit: bool) -> Set {
    let low = a & ((1 << e) - 1);
    let high = (a >> e) << (e + 1);
    low | high | (Set::from(bit) << e)
}

fn remove_bit(a: Set, e: usize) -> Set {
    (a & ((1 << e) - 1)) | ((a >> (e + 1)) << e)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn constructed_masses_are_valid((_n, ms) in frame_and_masses(1, 9)) {
        assert_valid(&ms[0])?;
    }

    #[test]
    fn bel_le_pl_and_duality(
        (n, ms) in frame_and_masses(1, 9),
        sets in prop::collection::vec(any::<u32>(), 8),
    ) {
        let m = &ms[0];
        let theta: Set = (1 << n) - 1;
        let dense = Mass::from_dense(n, m.to_dense()).unwrap();
        let sparse = Mass::from_focal(n, m.focal()).unwrap();
        for a in sets {
            let a = a & theta;
            let (b, p) = (m.bel(a), m.pl(a));
            prop_assert!((0.0..=1.0).contains(&b) && (0.0..=1.0).contains(&p));
            prop_assert!(b <= p + TOL, "Bel {b} > Pl {p} for {a:#b}");
            prop_assert!((p - (1.0 - m.bel(theta & !a))).abs() <= TOL);
            // Both storage forms answer alike.
            prop_assert!((dense.bel(a) - sparse.bel(a)).abs() <= TOL);
            prop_assert!((dense.pl(a) - sparse.pl(a)).abs() <= TOL);
            // Bel from its definition (eq. 1).
            let direct: f64 = m.focal().iter().filter(|(s, _)| s & !a == 0).map(|x| x.1).sum();
            prop_assert!((b - direct).abs() <= TOL);
        }
        prop_assert!((m.bel(theta) - 1.0).abs() <= TOL);
        prop_assert_eq!(m.pl(0), 0.0);
    }

    #[test]
    fn paths_agree_with_each_other_and_with_eq3((_n, ms) in frame_and_masses(2, 8)) {
        let (a, b) = (&ms[0], &ms[1]);
        let reference = naive_combine(a, b);
        let results = [Path::Dense, Path::PairwiseSorted, Path::PairwiseScatter]
            .map(|p| a.combine_via(b, p));
        let auto = a.combine(b);
        match reference {
            None => {
                for r in results.iter().chain([&auto]) {
                    prop_assert_eq!(r.as_ref().unwrap_err(), &DsError::TotalConflict);
                }
            }
            Some((want, k)) => {
                let want = Mass::from_dense(a.frame_size(), want).unwrap();
                for r in results.iter().chain([&auto]) {
                    let c = r.as_ref().expect("combines");
                    assert_valid(&c.mass)?;
                    assert_close(&c.mass, &want, "path vs eq. 3")?;
                    prop_assert!((c.conflict - k).abs() <= TOL, "K {} vs {k}", c.conflict);
                }
            }
        }
        // The forced public wrappers too.
        if let (Ok(d), Ok(s)) = (a.combine_dense(b), a.combine_sparse(b)) {
            assert_close(&d.mass, &s.mass, "combine_dense vs combine_sparse")?;
        }
    }

    #[test]
    fn combination_is_commutative((_n, ms) in frame_and_masses(2, 9)) {
        let (a, b) = (&ms[0], &ms[1]);
        match (a.combine(b), b.combine(a)) {
            (Ok(x), Ok(y)) => {
                assert_valid(&x.mass)?;
                assert_close(&x.mass, &y.mass, "a⊕b vs b⊕a")?;
                prop_assert!((x.conflict - y.conflict).abs() <= TOL);
            }
            (Err(e), Err(f)) => prop_assert_eq!(e, f),
            (x, y) => prop_assert!(false, "one order failed: {:?} / {:?}", x.err(), y.err()),
        }
    }

    #[test]
    fn combination_is_associative((_n, ms) in frame_and_masses(3, 8)) {
        let (a, b, c) = (&ms[0], &ms[1], &ms[2]);
        let left = a.combine(b).and_then(|ab| ab.mass.combine(c));
        let right = b.combine(c).and_then(|bc| a.combine(&bc.mass));
        match (left, right) {
            (Ok(l), Ok(r)) => {
                assert_valid(&l.mass)?;
                assert_close(&l.mass, &r.mass, "(a⊕b)⊕c vs a⊕(b⊕c)")?;
            }
            // Total conflict is a property of the three together: then it must show whichever
            // way round (one side may hit it in its first step, the other in its second).
            (Err(DsError::TotalConflict), Err(DsError::TotalConflict)) => {}
            (l, r) => prop_assert!(false, "{:?} / {:?}", l.err(), r.err()),
        }
    }

    #[test]
    fn vacuous_is_the_identity((n, ms) in frame_and_masses(1, 10)) {
        let v = Mass::vacuous(n).unwrap();
        for p in [Path::Dense, Path::PairwiseSorted, Path::PairwiseScatter] {
            let c = ms[0].combine_via(&v, p).unwrap();
            prop_assert_eq!(c.conflict, 0.0);
            assert_close(&c.mass, &ms[0], "m ⊕ vacuous vs m")?;
            let c = v.combine_via(&ms[0], p).unwrap();
            assert_close(&c.mass, &ms[0], "vacuous ⊕ m vs m")?;
        }
    }

    #[test]
    fn expansion_preserves_plausibility(
        (n, ms) in frame_and_masses(1, 9),
        sets in prop::collection::vec(any::<u32>(), 8),
    ) {
        let m = &ms[0];
        let e = m.expand().unwrap();
        assert_valid(&e)?;
        prop_assert_eq!(e.frame_size(), n + 1);
        let new: Set = 1 << n;
        // Pl(H_new) = Pl(N), and Bel(H_new) = 0 (Sec. III-B).
        prop_assert!((e.pl(new) - e.pl(1)).abs() <= TOL);
        prop_assert!((e.pl(new) - m.pl(1)).abs() <= TOL);
        prop_assert_eq!(e.bel(new), 0.0);
        let theta: Set = (1 << n) - 1;
        for a in sets {
            let a = a & theta;
            // Every old set keeps its plausibility.
            prop_assert!((e.pl(a) - m.pl(a)).abs() <= TOL, "Pl({a:#b})");
            // Sets without N keep their belief.
            if a & 1 == 0 {
                prop_assert!((e.bel(a) - m.bel(a)).abs() <= TOL, "Bel({a:#b})");
            }
            // Eq. 5 literally: masses of sets with N move to A ∪ {H_new}.
            let want = if a & 1 != 0 { 0.0 } else { m.mass(a) };
            prop_assert_eq!(e.mass(a), want);
            if a & 1 != 0 {
                prop_assert_eq!(e.mass(a | new), m.mass(a));
            }
        }
    }

    #[test]
    fn conditioning_is_dempster_with_a_categorical_mass(
        (n, ms) in frames_and_masses(2, 1, 9),
        pick in any::<usize>(),
    ) {
        let m = &ms[0];
        let e = 1 + pick % (n - 1);
        let theta: Set = (1 << n) - 1;
        let categorical = Mass::from_focal(n, [(theta & !(1 << e), 1.0)]).unwrap();
        match (m.condition_remove(e), m.combine(&categorical)) {
            (Ok(c), Ok(want)) => {
                assert_valid(&c.mass)?;
                prop_assert_eq!(c.mass.frame_size(), n - 1);
                prop_assert!((c.conflict - want.conflict).abs() <= TOL);
                for a in 1..=theta {
                    if a & (1 << e) != 0 {
                        prop_assert_eq!(want.mass.mass(a), 0.0);
                    } else {
                        let got = c.mass.mass(remove_bit(a, e));
                        prop_assert!((got - want.mass.mass(a)).abs() <= TOL);
                    }
                }
            }
            (Err(DsError::TotalConflict), Err(DsError::TotalConflict)) => {}
            (x, y) => prop_assert!(false, "{:?} / {:?}", x.err(), y.err()),
        }
    }

    #[test]
    fn merge_preserves_bel_and_pl_of_lifted_sets(
        (n, ms) in frames_and_masses(2, 1, 9),
        p1 in any::<usize>(),
        p2 in any::<usize>(),
        sets in prop::collection::vec(any::<u32>(), 8),
    ) {
        let m = &ms[0];
        let from = 1 + p1 % (n - 1);
        let into = (from + 1 + p2 % (n - 1)) % n; // any element but `from`, N included
        let g = m.merge(from, into).unwrap();
        assert_valid(&g)?;
        prop_assert_eq!(g.frame_size(), n - 1);
        let into_new = if into > from { into - 1 } else { into };
        let theta_new: Set = (1 << (n - 1)) - 1;
        for a in sets {
            let a = a & theta_new;
            // A set of the merged frame corresponds to the old set with `from` added iff it
            // holds `into`.
            let lifted = insert_bit(a, from, a & (1 << into_new) != 0);
            prop_assert!((g.bel(a) - m.bel(lifted)).abs() <= TOL);
            prop_assert!((g.pl(a) - m.pl(lifted)).abs() <= TOL);
        }
        // `from`'s plausibility went to `into`.
        prop_assert!((g.pl(1 << into_new) - m.pl((1 << into) | (1 << from))).abs() <= TOL);
    }

    #[test]
    fn transforms_match_their_definition_and_invert(n in 0usize..=8, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let v: Vec<f64> = (0..1usize << n).map(|_| rng.random::<f64>()).collect();
        let mut q = v.clone();
        zeta_superset(&mut q);
        for (a, &qa) in q.iter().enumerate() {
            let want: f64 = (0..v.len()).filter(|b| b & a == a).map(|b| v[b]).sum();
            prop_assert!((qa - want).abs() <= TOL);
        }
        mobius_superset(&mut q);
        for (x, y) in q.iter().zip(&v) {
            prop_assert!((x - y).abs() <= TOL);
        }
    }
}

/// The plain radix-2 transform, one pass per bit: reference for the blocked, radix-8 one.
fn zeta_reference(q: &mut [f64]) {
    let n = q.len().trailing_zeros();
    for i in 0..n {
        let h = 1usize << i;
        for a in 0..q.len() {
            if a & h == 0 {
                q[a] += q[a | h];
            }
        }
    }
}

#[test]
fn blocked_transforms_match_the_reference_at_large_frames() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // Around and beyond the L1 (2^12) and L2 (2^15) blocks, both parities of the high bits.
    for n in [11usize, 12, 13, 14, 15, 16, 17, 18] {
        let v: Vec<f64> = (0..1usize << n).map(|_| rng.random::<f64>()).collect();
        let (mut q, mut r) = (v.clone(), v.clone());
        zeta_superset(&mut q);
        zeta_reference(&mut r);
        let d = q
            .iter()
            .zip(&r)
            .map(|(x, y)| (x - y).abs() / y.max(1.0))
            .fold(0.0, f64::max);
        assert!(d <= 1e-12, "n = {n}: relative error {d:e}");
        mobius_superset(&mut q);
        let d = q
            .iter()
            .zip(&v)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(d <= 1e-6, "n = {n}: round trip error {d:e}");
    }
}

#[test]
fn paths_agree_at_the_frame_limit() {
    // The global b.p.a. grown to |Θ| = MAX_FRAME by expansions and simple supports (eq. 6),
    // then combined with a dense random evidence mass by every path.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut global = Mass::from_focal(1, [(1, 1.0)]).unwrap();
    for k in 1..MAX_FRAME {
        global = global.expand().unwrap();
        let support = Mass::simple_support(k + 1, 1 << k, rng.random_range(0.05..0.5)).unwrap();
        global = global.combine(&support).unwrap().mass;
    }
    assert_eq!(global.frame_size(), MAX_FRAME);
    let n = MAX_FRAME;
    let mut v: Vec<f64> = (0..1usize << n).map(|_| rng.random::<f64>()).collect();
    v[0] = 0.0;
    let s: f64 = v.iter().sum();
    v.iter_mut().for_each(|x| *x /= s);
    let evidence = Mass::from_dense(n, v).unwrap();
    assert!(evidence.is_dense());
    let dense = global.combine_via(&evidence, Path::Dense).unwrap();
    let scatter = global
        .combine_via(&evidence, Path::PairwiseScatter)
        .unwrap();
    let d = dense.mass.max_abs_diff(&scatter.mass).unwrap();
    assert!(d <= TOL, "max |Δm| = {d:e}");
    assert!((dense.conflict - scatter.conflict).abs() <= TOL);
    assert!((dense.mass.total() - 1.0).abs() <= TOL);
    assert_eq!(
        global.expand().unwrap_err(),
        DsError::FrameFull { limit: MAX_FRAME }
    );
}
