//! Odometry: the robot's known error model and first-order propagation of the pose of each vertex
//! relative to the start vertex v_0 (Sec. III-A, the density U_{v_i,v_0}).
//!
//! # Model
//! The state is (x, y, θ) of a vertex relative to v_0, where θ is the heading *leaving* the vertex.
//! v_0 = (0, 0, 0) with zero covariance. Corner event i (edge length ℓ_i, turn Δθ_i) gives
//!
//! ```text
//! p_i = p_{i-1} + ℓ_i (cos θ_{i-1}, sin θ_{i-1}),   θ_i = θ_{i-1} + Δθ_i
//! Σ_i = F Σ_{i-1} Fᵀ + G Q Gᵀ,   Q = diag(σ_ℓ², σ_θ²)
//! F = [[1, 0, −ℓ sin θ], [0, 1, ℓ cos θ], [0, 0, 1]],   G = [[cos θ, 0], [sin θ, 0], [0, 1]]
//! ```
//!
//! with θ = θ_{i-1}, σ_ℓ = max(sigma_length · ℓ, sigma_length_floor) and
//! σ_θ = max(sigma_turn · |Δθ|, sigma_turn_floor) (at an exterior corner the floor is
//! `sigma_turn_floor_exterior` when set) — the paper's experiments use σ proportional to
//! the measurement (Fig. 3, "σ%"); applying the same proportionality to turns is the reading of
//! `algorithm-notes.md`. The 2×2 position block of Σ_i is the covariance of U_{v_i,v_0}.
//!
//! Invariants (tested): Σ stays symmetric positive semi-definite; exact measurements of a closed
//! polygon return the mean to the origin; each step adds G Q Gᵀ ⪰ 0 to F Σ Fᵀ, so the heading
//! variance never decreases. The trace of Σ (and the position variance) CAN decrease: after a
//! U-turn the heading error of the way out cancels part of the lateral error on the way back
//! (`tests/numeric_props.rs`). Splitting an edge at a straight-through corner leaves the mean
//! unchanged and, σ being proportional to the length, lowers the along-track variance by
//! 2 σ_ℓ² ℓ₁ ℓ₂.

use hal::CornerKind;
use serde::{Deserialize, Serialize};

/// The robot's *known* odometry error model, used by the mapper for confidence regions (Sec. III-A)
/// and for σ̂ of eq. 7.
///
/// Standard deviations are proportional to the measurement, as in the paper's experiments
/// (Fig. 3: "standard deviation directly proportional to the length of a measurement"). The floors
/// keep the covariance from being singular for very short edges or straight-through corners; they
/// are 0 by default (the paper's model).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OdometryModel {
    /// σ of a path-length measurement as a fraction of its length (0.10 = "σ% = 10").
    pub sigma_length: f64,
    /// σ of a heading change as a fraction of the magnitude of the turn, radians per radian.
    pub sigma_turn: f64,
    /// Lower bound on σ of a path length, metres (default 0: the paper's purely proportional model).
    pub sigma_length_floor: f64,
    /// Lower bound on σ of a heading change, radians (default 0).
    pub sigma_turn_floor: f64,
    /// Lower bound on σ of the heading change at an exterior corner, radians; `None` (the
    /// default): `sigma_turn_floor`, as at an interior one. A wall follower measures the two
    /// kinds differently (an in-place turn beside a wall, an arc with no wall in sight), so
    /// their errors can differ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_turn_floor_exterior: Option<f64>,
}

impl OdometryModel {
    /// The paper's model: σ = `sigma_percent` % of the measurement, for lengths and turns alike,
    /// no floors. `OdometryModel::paper(10.0)` has `sigma_length = sigma_turn = 0.10`.
    pub fn paper(sigma_percent: f64) -> Self {
        Self {
            sigma_length: sigma_percent / 100.0,
            sigma_turn: sigma_percent / 100.0,
            sigma_length_floor: 0.0,
            sigma_turn_floor: 0.0,
            sigma_turn_floor_exterior: None,
        }
    }

    /// σ of a path-length measurement of `length` metres (also σ̂ of eq. 7 at ℓ̂).
    pub fn length_sigma(&self, length: f64) -> f64 {
        (self.sigma_length * length.abs()).max(self.sigma_length_floor)
    }

    /// σ of a measured heading change `turn` (radians) at an interior corner.
    pub fn turn_sigma(&self, turn: f64) -> f64 {
        self.turn_sigma_at(turn, CornerKind::Interior)
    }

    /// σ of a measured heading change `turn` (radians) at a corner of `kind`.
    pub fn turn_sigma_at(&self, turn: f64, kind: CornerKind) -> f64 {
        let floor = match kind {
            CornerKind::Interior => self.sigma_turn_floor,
            CornerKind::Exterior => self
                .sigma_turn_floor_exterior
                .unwrap_or(self.sigma_turn_floor),
        };
        (self.sigma_turn * turn.abs()).max(floor)
    }
}

impl Default for OdometryModel {
    /// σ% = 10, the middle of the paper's range 4 … 16 (Fig. 3).
    fn default() -> Self {
        Self::paper(10.0)
    }
}

/// A Gaussian pose estimate of a vertex relative to v_0: mean (x, y, θ) and its 3×3 covariance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseEstimate {
    /// Mean (x metres, y metres, θ radians in (−π, π]); θ is the heading leaving the vertex.
    pub mean: [f64; 3],
    /// Covariance of (x, y, θ), symmetric positive semi-definite.
    pub covariance: [[f64; 3]; 3],
}

impl PoseEstimate {
    /// The start vertex v_0: the origin of the map, known exactly.
    pub fn origin() -> Self {
        Self {
            mean: [0.0; 3],
            covariance: [[0.0; 3]; 3],
        }
    }

    /// Position (x, y) of the mean.
    pub fn position(&self) -> [f64; 2] {
        [self.mean[0], self.mean[1]]
    }

    /// The 2×2 position block of the covariance: the covariance of U_{v_i,v_0} (Sec. III-A).
    pub fn position_covariance(&self) -> [[f64; 2]; 2] {
        let c = &self.covariance;
        [[c[0][0], c[0][1]], [c[1][0], c[1][1]]]
    }

    /// The estimate of the next vertex after travelling `length` along the current heading and then
    /// turning by `turn` at an interior corner (first-order propagation, see the module header).
    #[must_use]
    pub fn propagate(&self, length: f64, turn: f64, model: &OdometryModel) -> Self {
        self.propagate_at(length, turn, CornerKind::Interior, model)
    }

    /// As [`propagate`](Self::propagate), the turn made at a corner of `kind`.
    #[must_use]
    pub fn propagate_at(
        &self,
        length: f64,
        turn: f64,
        kind: CornerKind,
        model: &OdometryModel,
    ) -> Self {
        let [x, y, th] = self.mean;
        let (s, c) = th.sin_cos();
        let mean = [x + length * c, y + length * s, wrap_angle(th + turn)];

        let f = [
            [1.0, 0.0, -length * s],
            [0.0, 1.0, length * c],
            [0.0, 0.0, 1.0],
        ];
        let g = [[c, 0.0], [s, 0.0], [0.0, 1.0]];
        let sl = model.length_sigma(length);
        let st = model.turn_sigma_at(turn, kind);
        let q = [sl * sl, st * st];

        let p = &self.covariance;
        let mut out = [[0.0; 3]; 3];
        for (r, row) in out.iter_mut().enumerate() {
            for (col, v) in row.iter_mut().enumerate() {
                // (F Σ Fᵀ)[r][col]
                let mut acc = 0.0;
                for a in 0..3 {
                    if f[r][a] == 0.0 {
                        continue;
                    }
                    for b in 0..3 {
                        acc += f[r][a] * p[a][b] * f[col][b];
                    }
                }
                // (G Q Gᵀ)[r][col]
                acc += g[r][0] * q[0] * g[col][0] + g[r][1] * q[1] * g[col][1];
                *v = acc;
            }
        }
        // Keep exact symmetry (rounding would otherwise let it drift).
        for (r, col) in [(0, 1), (0, 2), (1, 2)] {
            let m = 0.5 * (out[r][col] + out[col][r]);
            out[r][col] = m;
            out[col][r] = m;
        }
        Self {
            mean,
            covariance: out,
        }
    }
}

/// Wraps an angle to (−π, π].
pub(crate) fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    if a > -PI && a <= PI {
        return a;
    }
    let mut r = a.rem_euclid(2.0 * PI);
    if r > PI {
        r -= 2.0 * PI;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn an_exterior_turn_takes_its_own_floor_when_set() {
        let mut m = OdometryModel {
            sigma_turn: 0.01,
            sigma_turn_floor: 0.05,
            ..OdometryModel::paper(10.0)
        };
        let turn = -FRAC_PI_2;
        // Unset: both kinds share the floor.
        assert_eq!(m.turn_sigma_at(turn, CornerKind::Exterior), 0.05);
        m.sigma_turn_floor_exterior = Some(0.2);
        assert_eq!(m.turn_sigma_at(turn, CornerKind::Exterior), 0.2);
        assert_eq!(m.turn_sigma_at(turn, CornerKind::Interior), 0.05);
        assert_eq!(m.turn_sigma(turn), 0.05);
        // The proportional term still wins when it is larger.
        m.sigma_turn = 1.0;
        assert_eq!(m.turn_sigma_at(turn, CornerKind::Exterior), FRAC_PI_2);
        // And it reaches the heading variance of the vertex.
        m.sigma_turn = 0.0;
        let o = PoseEstimate::origin();
        let ext = o.propagate_at(1.0, turn, CornerKind::Exterior, &m);
        let int = o.propagate_at(1.0, turn, CornerKind::Interior, &m);
        assert!((ext.covariance[2][2] - 0.04).abs() < 1e-15);
        assert!((int.covariance[2][2] - 0.0025).abs() < 1e-15);
        // Unset, the model serialises as before the field existed.
        let json = serde_json::to_string(&OdometryModel::paper(8.0)).unwrap();
        assert!(!json.contains("exterior"), "{json}");
    }

    #[test]
    fn one_straight_step_has_the_closed_form_covariance() {
        let m = OdometryModel::paper(10.0);
        let p = PoseEstimate::origin().propagate(2.0, FRAC_PI_2, &m);
        assert!((p.mean[0] - 2.0).abs() < 1e-15 && p.mean[1].abs() < 1e-15);
        assert!((p.mean[2] - FRAC_PI_2).abs() < 1e-15);
        let c = p.covariance;
        // σ_ℓ = 0.1·2 = 0.2 along x; nothing across (the heading at v_0 is exact);
        // σ_θ = 0.1·π/2 on the turn made at v_1.
        assert!((c[0][0] - 0.04).abs() < 1e-15);
        assert_eq!(c[1][1], 0.0);
        assert_eq!(c[0][1], 0.0);
        assert!((c[2][2] - (0.1 * FRAC_PI_2).powi(2)).abs() < 1e-15);
        assert_eq!(c[0][2], 0.0);
        assert_eq!(c[1][2], 0.0);
    }

    #[test]
    fn second_step_picks_up_lateral_variance_from_the_turn() {
        let m = OdometryModel::paper(10.0);
        let p1 = PoseEstimate::origin().propagate(2.0, FRAC_PI_2, &m);
        let p2 = p1.propagate(3.0, FRAC_PI_2, &m);
        let st2 = (0.1 * FRAC_PI_2).powi(2);
        // Heading π/2 with variance st2 moving 3 m: x gets 3²·st2 lateral variance, plus the first
        // edge's 0.04; y gets (0.3)² along-track.
        let c = p2.covariance;
        assert!((c[0][0] - (0.04 + 9.0 * st2)).abs() < 1e-12, "{c:?}");
        assert!((c[1][1] - 0.09).abs() < 1e-12, "{c:?}");
        assert!(c[0][1].abs() < 1e-12);
        // θ correlates with x through the lateral displacement: cov(x, θ) = −3·st2.
        assert!((c[0][2] + 3.0 * st2).abs() < 1e-12);
    }

    #[test]
    fn exact_square_returns_to_origin_with_growing_covariance() {
        let m = OdometryModel::paper(8.0);
        let mut p = PoseEstimate::origin();
        let mut last_trace = 0.0;
        for _ in 0..4 {
            p = p.propagate(4.0, FRAC_PI_2, &m);
            let tr = p.covariance[0][0] + p.covariance[1][1] + p.covariance[2][2];
            assert!(tr > last_trace);
            last_trace = tr;
        }
        assert!(
            p.mean[0].abs() < 1e-12 && p.mean[1].abs() < 1e-12,
            "{:?}",
            p.mean
        );
        assert!(p.mean[2].abs() < 1e-12, "{:?}", p.mean);
        // Symmetric and PSD (2x2 minors and determinant of the position block).
        let c = p.covariance;
        for (r, row) in c.iter().enumerate() {
            for (col, v) in row.iter().enumerate() {
                assert_eq!(*v, c[col][r]);
            }
        }
        assert!(c[0][0] * c[1][1] - c[0][1] * c[0][1] > 0.0);
    }

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        for a in [-7.0, -PI, -1.0, 0.0, 1.0, PI, 4.0, 10.0, 2.0 * PI] {
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            let laps = (w - a) / (2.0 * PI);
            assert!((laps - laps.round()).abs() < 1e-12, "{a} -> {w}");
        }
    }
}
