//! Hand-computed examples and error cases for the Dempster-Shafer engine.

use super::*;

const A: Set = 0b001;
const B: Set = 0b010;
const C: Set = 0b100;
const TOL: f64 = 1e-12;

fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= TOL
}

/// The combination both paths must produce for the example in `classic_two_source_example`.
fn check_classic(c: &Combination) {
    // Products: {a}∩{b,c} = ∅ 0.30 (K), {a} 0.20, {b} 0.18 + 0.12, {b,c} 0.12, Θ 0.08; 1 − K = 0.7.
    assert!(close(c.conflict, 0.3), "K = {}", c.conflict);
    let m = &c.mass;
    assert!(close(m.mass(A), 2.0 / 7.0));
    assert!(close(m.mass(B), 3.0 / 7.0));
    assert!(close(m.mass(B | C), 6.0 / 35.0));
    assert!(close(m.mass(A | B | C), 4.0 / 35.0));
    assert_eq!(m.focal_count(), 4);
    assert!(close(m.bel(B | C), 3.0 / 7.0 + 6.0 / 35.0));
    assert!(close(m.pl(C), 6.0 / 35.0 + 4.0 / 35.0));
    assert!(close(m.pl(A), 2.0 / 7.0 + 4.0 / 35.0));
}

#[test]
fn classic_two_source_example() {
    let m1 = Mass::from_focal(3, [(A, 0.5), (B, 0.3), (A | B | C, 0.2)]).unwrap();
    let m2 = Mass::simple_support(3, B | C, 0.6).unwrap();
    check_classic(&m1.combine(&m2).unwrap());
    check_classic(&m1.combine_sparse(&m2).unwrap());
    check_classic(&m1.combine_dense(&m2).unwrap());
}

#[test]
fn zadeh_example_near_total_conflict() {
    // Zadeh's example: K = 0.9999 and all of the surviving mass is on the doubtful element C.
    let m1 = Mass::from_focal(3, [(A, 0.99), (C, 0.01)]).unwrap();
    let m2 = Mass::from_focal(3, [(B, 0.99), (C, 0.01)]).unwrap();
    for c in [
        m1.combine_sparse(&m2).unwrap(),
        m1.combine_dense(&m2).unwrap(),
    ] {
        assert!((c.conflict - 0.9999).abs() < 1e-12);
        assert!((c.mass.mass(C) - 1.0).abs() < 1e-9);
        assert_eq!(c.mass.focal_count(), 1);
    }
}

#[test]
fn total_conflict_is_an_error_on_both_paths() {
    let m1 = Mass::from_focal(3, [(A, 1.0)]).unwrap();
    let m2 = Mass::from_focal(3, [(B, 0.5), (C, 0.5)]).unwrap();
    assert_eq!(m1.combine(&m2).unwrap_err(), DsError::TotalConflict);
    assert_eq!(m1.combine_sparse(&m2).unwrap_err(), DsError::TotalConflict);
    assert_eq!(m1.combine_dense(&m2).unwrap_err(), DsError::TotalConflict);
}

#[test]
fn vacuous_is_identity_and_bel_pl() {
    let v = Mass::vacuous(3).unwrap();
    assert_eq!(v.theta(), 0b111);
    assert_eq!(v.focal(), vec![(0b111, 1.0)]);
    assert_eq!(v.bel(A | B), 0.0);
    assert_eq!(v.pl(A), 1.0);
    assert_eq!(v.bel(0b111), 1.0);
    let m = Mass::from_focal(3, [(A, 0.25), (B | C, 0.75)]).unwrap();
    let c = m.combine(&v).unwrap();
    assert_eq!(c.conflict, 0.0);
    assert!(c.mass.max_abs_diff(&m).unwrap() < TOL);
}

#[test]
fn from_focal_sums_duplicates_drops_zeros_and_renormalises() {
    let m = Mass::from_focal(2, [(1, 0.25), (3, 0.0), (1, 0.25), (2, 0.5 + 5e-10)]).unwrap();
    assert_eq!(m.focal_count(), 2);
    assert!(close(m.mass(1), 0.25 / (1.0 + 5e-10) * 2.0));
    assert!(close(m.total(), 1.0));
    assert_eq!(m.mass(3), 0.0);
    // Out-of-frame sets have no mass.
    assert_eq!(m.mass(0b100), 0.0);
}

#[test]
fn input_errors() {
    use DsError::*;
    assert_eq!(Mass::vacuous(0).unwrap_err(), FrameTooSmall);
    assert_eq!(Mass::vacuous(21).unwrap_err(), FrameFull { limit: 20 });
    assert_eq!(
        Mass::from_focal(2, [(0b100, 1.0)]).unwrap_err(),
        SetOutsideFrame {
            set: 0b100,
            frame: 2
        }
    );
    assert_eq!(
        Mass::from_focal(2, [(0, 0.5), (3, 0.5)]).unwrap_err(),
        EmptySet
    );
    assert!(matches!(
        Mass::from_focal(2, [(1, -0.5), (3, 1.5)]).unwrap_err(),
        InvalidMass { .. }
    ));
    assert!(matches!(
        Mass::from_focal(2, [(1, f64::NAN)]).unwrap_err(),
        InvalidMass { .. }
    ));
    assert!(matches!(
        Mass::from_focal(2, [(1, 0.5)]).unwrap_err(),
        InvalidMass { .. }
    ));
    assert!(matches!(
        Mass::from_dense(2, vec![0.0, 1.0]).unwrap_err(),
        InvalidMass { .. }
    ));
    assert_eq!(
        Mass::from_dense(2, vec![0.5, 0.5, 0.0, 0.0]).unwrap_err(),
        EmptySet
    );
    assert!(matches!(
        Mass::simple_support(2, 1, 1.5).unwrap_err(),
        InvalidMass { .. }
    ));
    assert_eq!(Mass::simple_support(2, 0, 0.5).unwrap_err(), EmptySet);
    // Tiny negative noise is accepted as 0.
    let m = Mass::from_dense(2, vec![0.0, -1e-13, 0.5, 0.5]).unwrap();
    assert_eq!(m.mass(1), 0.0);
    let v2 = Mass::vacuous(2).unwrap();
    let v3 = Mass::vacuous(3).unwrap();
    assert_eq!(
        v2.combine(&v3).unwrap_err(),
        FrameMismatch { left: 2, right: 3 }
    );
    assert_eq!(v3.condition_remove(0).unwrap_err(), NoneElement);
    assert_eq!(
        v3.condition_remove(3).unwrap_err(),
        ElementOutsideFrame {
            element: 3,
            frame: 3
        }
    );
    assert_eq!(v3.merge(1, 1).unwrap_err(), SameElement { element: 1 });
    assert_eq!(v3.merge(0, 1).unwrap_err(), NoneElement);
    assert_eq!(
        v3.merge(1, 5).unwrap_err(),
        ElementOutsideFrame {
            element: 5,
            frame: 3
        }
    );
}

#[test]
fn expand_follows_eq5() {
    // Θ = {N, H1}: m({N}) = 0.2, m({H1}) = 0.5, m(Θ) = 0.3.
    let m = Mass::from_focal(2, [(0b01, 0.2), (0b10, 0.5), (0b11, 0.3)]).unwrap();
    let e = m.expand().unwrap();
    assert_eq!(e.frame_size(), 3);
    assert_eq!(e.focal(), vec![(0b010, 0.5), (0b101, 0.2), (0b111, 0.3)]);
    assert!(close(e.pl(0b100), e.pl(0b001)));
    assert!(close(e.pl(0b010), m.pl(0b10)));
    assert_eq!(e.bel(0b100), 0.0);
    let mut full = Mass::vacuous(MAX_FRAME - 1).unwrap();
    full = full.expand().unwrap();
    assert_eq!(full.frame_size(), MAX_FRAME);
    assert_eq!(
        full.expand().unwrap_err(),
        DsError::FrameFull { limit: MAX_FRAME }
    );
}

#[test]
fn condition_remove_hand_example() {
    // Θ = {N, H1, H2}; reject H1.
    let m = Mass::from_focal(3, [(0b010, 0.4), (0b110, 0.3), (0b111, 0.3)]).unwrap();
    let c = m.condition_remove(1).unwrap();
    assert!(close(c.conflict, 0.4));
    assert_eq!(c.mass.frame_size(), 2);
    // {H1,H2} -> {H2} -> bit 1 after compaction; Θ -> {N,H2} -> 0b11.
    assert!(close(c.mass.mass(0b10), 0.5));
    assert!(close(c.mass.mass(0b11), 0.5));
    let all_on_h1 = Mass::from_focal(3, [(0b010, 1.0)]).unwrap();
    assert_eq!(
        all_on_h1.condition_remove(1).unwrap_err(),
        DsError::TotalConflict
    );
}

#[test]
fn merge_hand_example() {
    // Θ = {N, H1, H2}; merge H2 into H1.
    let m = Mass::from_focal(3, [(0b100, 0.4), (0b110, 0.1), (0b101, 0.2), (0b011, 0.3)]).unwrap();
    let g = m.merge(2, 1).unwrap();
    assert_eq!(g.frame_size(), 2);
    assert!(close(g.mass(0b10), 0.5));
    assert!(close(g.mass(0b11), 0.5));
    // Merge H1 into H2 instead: H2 is renumbered to bit 1.
    let h = m.merge(1, 2).unwrap();
    assert!(close(h.mass(0b10), 0.5));
    assert!(close(h.mass(0b11), 0.5));
}

#[test]
fn dense_and_sparse_storage_choice() {
    let n = 6;
    let v: Vec<f64> = (0..64)
        .map(|a| if a == 0 { 0.0 } else { 1.0 / 63.0 })
        .collect();
    let d = Mass::from_dense(n, v).unwrap();
    assert!(d.is_dense());
    assert!(!Mass::vacuous(n).unwrap().is_dense());
    assert!(close(d.bel(d.theta()), 1.0));
    assert!(close(d.pl(1), 32.0 / 63.0));
}

#[test]
fn serde_round_trip_validates() {
    let m = Mass::from_focal(3, [(A, 0.25), (B | C, 0.75)]).unwrap();
    let text = serde_json::to_string(&m).unwrap();
    assert_eq!(text, r#"{"frame":3,"focal":[[1,0.25],[6,0.75]]}"#);
    let back: Mass = serde_json::from_str(&text).unwrap();
    assert_eq!(back.max_abs_diff(&m), Some(0.0));
    let bad = serde_json::from_str::<Mass>(r#"{"frame":3,"focal":[[8,1.0]]}"#);
    assert!(bad.unwrap_err().to_string().contains("not a subset"));
    let c = m.combine(&Mass::vacuous(3).unwrap()).unwrap();
    let text = serde_json::to_string(&c).unwrap();
    assert!(text.contains(r#""conflict":0.0"#));
}

#[test]
fn debug_output_is_bounded() {
    let n = 12;
    let v: Vec<f64> = (0..1usize << n)
        .map(|a| if a == 0 { 0.0 } else { 1.0 / 4095.0 })
        .collect();
    let m = Mass::from_dense(n, v).unwrap();
    let text = format!("{m:?}");
    assert!(text.contains("focal_not_shown: 4031"), "{text}");
    assert!(text.len() < 4000);
}

#[test]
fn simple_support_clamps_rounding_noise() {
    let m = Mass::simple_support(2, 0b10, 1.0 + 1e-12).unwrap();
    assert_eq!(m.focal(), vec![(0b10, 1.0)]);
    let m = Mass::simple_support(2, 0b10, -1e-13).unwrap();
    assert_eq!(m.focal(), vec![(0b11, 1.0)]);
    assert!(Mass::simple_support(2, 0b10, f64::NAN).is_err());
}
