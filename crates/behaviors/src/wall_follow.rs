//! The wall-following control law (canonical frame: wall on the right).
//!
//! A cascade of two proportional terms, which together act as a PD controller on the distance:
//! the distance error `e = distance − target` sets a desired heading relative to the wall,
//! `ψ* = clamp(−k_e·e, ±ψ_max)` (too far → head towards the wall), and the heading error sets the
//! turn rate, `ω = clamp(k_ψ·(ψ* − ψ), ±ω_max)`, with the robot's heading relative to the wall
//! `ψ = −φ` from the wall estimate. Since `ė = v·sin ψ`, the heading term is the derivative term
//! of the distance loop. With no angle estimate (only one ranger sees the wall) `ψ` is taken as
//! 0 and the gain halved: a gentle proportional correction.

use crate::params::BehaviorParams;
use crate::wall::WallEstimate;

/// Forward speed (m/s) and turn rate (rad/s, CCW positive, canonical frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Twist {
    pub v: f64,
    pub omega: f64,
}

/// The turn rate that brings the robot to `follow_distance` along the wall.
pub(crate) fn follow(p: &BehaviorParams, wall: &WallEstimate, v: f64) -> Twist {
    let e = wall.distance - p.follow_distance;
    let max_psi = p.max_approach_deg.to_radians();
    let psi_des = (-p.distance_gain * e).clamp(-max_psi, max_psi);
    let (psi, gain) = match wall.angle {
        Some(phi) => (-phi, p.heading_gain),
        None => (0.0, 0.5 * p.heading_gain),
    };
    Twist {
        v,
        omega: (gain * (psi_des - psi)).clamp(-p.max_turn_rate, p.max_turn_rate),
    }
}

/// Wheel set-points for a twist: `v ∓ ω·base/2` over the maximum rim speed, saturated to
/// `[-1, 1]` while keeping the ratio (so the turn radius is kept when saturating).
pub(crate) fn wheels(t: Twist, base: f64, max_wheel_speed: f64) -> [f64; 2] {
    let l = (t.v - 0.5 * t.omega * base) / max_wheel_speed;
    let r = (t.v + 0.5 * t.omega * base) / max_wheel_speed;
    let m = l.abs().max(r.abs());
    if m > 1.0 {
        [l / m, r / m]
    } else {
        [l, r]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steers_towards_the_target() {
        let p = BehaviorParams::default();
        let far = WallEstimate {
            distance: 0.30,
            angle: Some(0.0),
        };
        assert!(
            follow(&p, &far, 0.18).omega < 0.0,
            "too far: turn right, towards the wall"
        );
        let near = WallEstimate {
            distance: 0.15,
            angle: Some(0.0),
        };
        assert!(follow(&p, &near, 0.18).omega > 0.0);
        let on = WallEstimate {
            distance: 0.20,
            angle: Some(0.0),
        };
        assert_eq!(follow(&p, &on, 0.18).omega, 0.0);
        // On target but heading into the wall (φ > 0): turn away.
        let into = WallEstimate {
            distance: 0.20,
            angle: Some(0.2),
        };
        assert!(follow(&p, &into, 0.18).omega > 0.0);
    }

    #[test]
    fn wheel_saturation_keeps_the_ratio() {
        let w = wheels(Twist { v: 0.3, omega: 2.0 }, 0.15, 0.3);
        assert!(w[1] <= 1.0 && w[0] < w[1]);
        let ratio = w[0] / w[1];
        let raw = (0.3 - 0.15) / (0.3 + 0.15);
        assert!((ratio - raw).abs() < 1e-12);
    }
}
