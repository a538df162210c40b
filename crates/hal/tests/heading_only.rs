//! `Odometry::heading_only`: the heading and the path length are those of the full dead
//! reckoning, bit for bit (the behaviours, and so a replay's commands, depend on that), and the
//! position it does not work out reads NaN, never a stale place.

use cornerbot_hal as hal;
use hal::spec::Wheels;
use hal::{Odometry, Pose2};
use proptest::prelude::*;

fn wheels() -> Wheels {
    Wheels {
        radius: 0.02,
        base: 0.15,
        counts_per_rev: 256,
    }
}

proptest! {
    // Invariant: over any count sequence (wrapping past i32::MAX included), from any start,
    // every step, heading and path length are identical; x and y are NaN.
    #[test]
    fn heading_and_path_length_are_bit_identical(
        start in (-10.0f64..10.0, -10.0f64..10.0, -7.0f64..7.0),
        first in any::<(i32, i32)>(),
        deltas in proptest::collection::vec((-600i32..600, -600i32..600), 1..200),
    ) {
        let pose = Pose2::new(start.0, start.1, start.2);
        let mut full = Odometry::new(wheels()).with_pose(pose);
        let mut heading = Odometry::new(wheels()).with_pose(pose).heading_only();
        prop_assert!(full.tracks_position() && !heading.tracks_position());
        let (mut l, mut r) = first;
        for &(dl, dr) in std::iter::once(&(0, 0)).chain(&deltas) {
            l = l.wrapping_add(dl);
            r = r.wrapping_add(dr);
            let (a, b) = (full.update([l, r]), heading.update([l, r]));
            prop_assert_eq!(a, b);
            let (p, q) = (full.pose(), heading.pose());
            prop_assert_eq!(p.theta.to_bits(), q.theta.to_bits());
            prop_assert!(q.x.is_nan() && q.y.is_nan(), "{:?}", q);
            prop_assert!(p.x.is_finite() && p.y.is_finite());
            prop_assert_eq!(full.path_length().to_bits(), heading.path_length().to_bits());
        }
    }
}

/// An odometry serialised before the switch existed reads back as a full one.
#[test]
fn an_old_serialised_odometry_tracks_the_position() {
    let mut o = Odometry::new(wheels());
    o.update([0, 0]);
    o.update([100, 140]);
    let text = ron::to_string(&o).unwrap();
    assert!(text.contains("position:true"), "{text}");
    let old = text.replace(",position:true", "");
    assert!(!old.contains("position"), "{old}");
    let back: Odometry = ron::from_str(&old).unwrap();
    assert!(back.tracks_position());
    assert_eq!(back, o);
    assert!(back.pose().x.is_finite());
}
