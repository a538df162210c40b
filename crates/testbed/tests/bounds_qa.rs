//! Resource bounds of the pictures: a trajectory of hours is drawn with a bounded number of
//! points, and a short one is drawn as it is.

use cornerbot_testbed as testbed;
use testbed::map_svg::{simplify, MapPicture, MAX_LINE_POINTS};

/// `n` samples at 10 Hz of a robot going round a 4 m × 3 m room at 0.15 m/s, with a wobble.
fn laps(n: usize) -> Vec<[f64; 2]> {
    let perimeter = 14.0;
    (0..n)
        .map(|i| {
            let s = (i as f64 * 0.015) % perimeter;
            let wobble = 0.01 * (i as f64 * 0.37).sin();
            match s {
                s if s < 4.0 => [s, 0.2 + wobble],
                s if s < 7.0 => [3.8 + wobble, s - 4.0],
                s if s < 11.0 => [11.0 - s, 2.8 + wobble],
                s => [0.2 + wobble, 14.0 - s],
            }
        })
        .collect()
}

fn polyline_points(svg: &str) -> Vec<usize> {
    svg.match_indices("<polyline points=\"")
        .map(|(i, m)| {
            let rest = &svg[i + m.len()..];
            rest[..rest.find('"').unwrap()].split_whitespace().count()
        })
        .collect()
}

#[test]
fn ten_hours_of_trajectory_make_a_small_picture() {
    // 10 simulated hours at 10 Hz.
    let truth = laps(360_001);
    let odometry: Vec<[f64; 2]> = truth.iter().map(|p| [p[0] * 1.01, p[1] * 0.99]).collect();
    let pic = MapPicture {
        title: "ten hours".into(),
        truth,
        odometry,
        ..MapPicture::default()
    };
    let svg = pic.to_svg();
    let lines = polyline_points(&svg);
    assert_eq!(lines.len(), 2);
    assert!(lines.iter().all(|&n| n <= MAX_LINE_POINTS), "{lines:?}");
    assert!(svg.len() < 200_000, "{} bytes", svg.len());
    assert_eq!(svg, pic.to_svg(), "deterministic");
}

#[test]
fn simplify_keeps_ends_and_shape_and_leaves_out_what_is_invisible() {
    // A straight line of many points is its two ends.
    let line: Vec<[f64; 2]> = (0..1000).map(|i| [f64::from(i), 2.0]).collect();
    assert_eq!(simplify(&line, 0.25, 100), vec![[0.0, 2.0], [999.0, 2.0]]);
    // A corner is kept.
    let corner = [
        [0.0, 0.0],
        [5.0, 0.0],
        [10.0, 0.0],
        [10.0, 5.0],
        [10.0, 10.0],
    ];
    assert_eq!(
        simplify(&corner, 0.25, 100),
        vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
    );
    // Short lines and non-finite points.
    assert!(simplify(&[], 0.25, 100).is_empty());
    assert_eq!(simplify(&[[1.0, 1.0]], 0.25, 100), vec![[1.0, 1.0]]);
    assert_eq!(
        simplify(&[[0.0, 0.0], [f64::NAN, 1.0], [2.0, 0.0]], 0.25, 100),
        vec![[0.0, 0.0], [2.0, 0.0]]
    );
    // Every point is within the tolerance of the simplified line when it fits the cap at it;
    // a tight cap still gives at most that many points, ends included.
    let wiggle: Vec<[f64; 2]> = (0..10_000)
        .map(|i| [f64::from(i) * 0.1, (f64::from(i) * 0.05).sin() * 50.0])
        .collect();
    let fine = simplify(&wiggle, 0.25, 10_000);
    assert!(fine.len() < 10_000 && fine.len() > 50, "{}", fine.len());
    let coarse = simplify(&wiggle, 0.25, 20);
    assert!(coarse.len() <= 20);
    assert_eq!(coarse.first(), wiggle.first());
    assert_eq!(coarse.last(), wiggle.last());
}
