//! Parameters of the loop-closing mapper: the paper's α, β, r* and error model, the two readings
//! of ambiguous details (η weighting of Algorithm 1, degrees of freedom of eq. 8), the frame limit
//! and the nth-lap settings of Sec. V-B. Every field has a documented default; `validate` says
//! which field is wrong and why.

use serde::{Deserialize, Serialize};

use crate::dempster::MAX_FRAME;
use crate::odometry::OdometryModel;

/// How Algorithm 1 weights the log terms of the probability information content η_A.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EtaWeighting {
    /// As printed: η_A = 1 + Σ_{i∈A} Φ_i log(Φ_i / p_A) / log|A|.
    #[default]
    Paper,
    /// Sudano's PIC of the renormalised Φ's: η_A = 1 + Σ_{i∈A} (Φ_i/p_A) log(Φ_i / p_A) / log|A|.
    Renormalised,
}

/// Which reading of Algorithm 1 (COMPUTE-BPA) turns the Φ's into a b.p.a. (`bpa` module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BpaReading {
    /// algorithm-notes.md: t_i = max(1, Σ (1 − η_A)), Φ_i bled off by Σ (1 − η_A)/t_i; the masses
    /// sum to one by construction. The project's default.
    #[default]
    // The alias is the spelling a RON file can write without `r#` (scenario `mapper:` sections).
    #[serde(alias = "mass_conserving")]
    MassConserving,
    /// As printed: t_i = max(1, Σ η_A), Φ_i ← t_i Φ_i, then divided by the total (as Dempster's
    /// rule would). A named variant for comparison.
    Printed,
}

/// Degrees of freedom of the χ² upper tail of eq. 8.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChiSquareDof {
    /// n = |L_i|, as printed.
    #[default]
    N,
    /// n = |L_i| − 1, the textbook count when ℓ̂ is the sample mean of L_i.
    #[serde(alias = "n_minus_one")]
    NMinusOne,
}

impl ChiSquareDof {
    /// Degrees of freedom for a set L_i of `n` measurements (n >= 2 whenever evidence is computed).
    pub fn degrees(self, n: usize) -> f64 {
        match self {
            ChiSquareDof::N => n as f64,
            ChiSquareDof::NMinusOne => n.saturating_sub(1).max(1) as f64,
        }
    }
}

/// nth-lap detection and merging (Sec. V-B).
///
/// For two live hypotheses H_a, H_b whose loop lengths (in edges) satisfy b = m·a, m >= 2, each
/// measurement that gives evidence on both is scored: it *does not distinguish them* when
/// min(Φ_a, Φ_b) >= `min_phi` (it supports both) and the probability information content of the
/// pair, η_{H_a,H_b} = 1 − H₂(Φ_a / (Φ_a + Φ_b)) (H₂ the binary entropy in bits, i.e. Sudano's
/// PIC of the renormalised pair), is <= `eta_max` ("close to zero"). When at least `min_count` of
/// the last `window` such measurements do not distinguish them, H_b is merged into H_a.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NthLapParams {
    /// Detect and merge at all (default true).
    pub enabled: bool,
    /// η_{H_a,H_b} at or below this counts as "close to zero" (default 0.2: Φ_a/Φ_b within a
    /// factor of about 3).
    pub eta_max: f64,
    /// Both Φ_a and Φ_b must be at least this for a measurement to "support both" (default 0.05,
    /// the usual 5 % significance level of a χ² test).
    pub min_phi: f64,
    /// Number of most recent joint measurements considered (default 4).
    pub window: usize,
    /// How many of them must not distinguish the pair ("frequently", default 3).
    pub min_count: usize,
}

impl Default for NthLapParams {
    fn default() -> Self {
        Self {
            enabled: true,
            eta_max: 0.2,
            min_phi: 0.05,
            window: 4,
            min_count: 3,
        }
    }
}

/// Every setting of the mapper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapperParams {
    /// Confidence level α of the hypothesis regions R^α (Sec. III-A). Default 0.99 (the paper's).
    pub alpha: f64,
    /// Acceptance threshold β on Bel({H_i}) (Sec. III-D). Default 0.99 (the paper's).
    pub beta: f64,
    /// Radius r* of the ball B^{r*}_{v0} of eq. 6, metres: no other vertex of the start vertex's
    /// kind lies this close to v_0. Default 0.5 m (2.5 robot lengths). The paper takes it from its
    /// mapping strategy (reference \[5\]); a testbed that knows the world should set it from the world.
    pub r_star: f64,
    /// The robot's *known* error model used by the mapper. Default σ% = 10.
    pub odometry: OdometryModel,
    /// Algorithm 1 η weighting. Default [`EtaWeighting::Paper`].
    pub eta: EtaWeighting,
    /// Degrees of freedom of eq. 8. Default [`ChiSquareDof::N`].
    pub dof: ChiSquareDof,
    /// Reading of Algorithm 1. Default [`BpaReading::MassConserving`] (algorithm-notes.md).
    pub bpa: BpaReading,
    /// Largest |Θ| (N included) the mapper lets the frame grow to, 2 ..= [`MAX_FRAME`]. When a new
    /// hypothesis would exceed it, the least plausible live hypothesis is dropped first. Default 10
    /// (9 live hypotheses, dense b.p.a.s of 1024 masses). Measured on noisy rectangle and L-room
    /// runs (σ% 3–16, 200 seeds each): outcomes identical for limits 10, 12 and 16, while the
    /// quiet path took 2× (12) and 17× (16) as long.
    pub max_frame: usize,
    /// nth-lap detection and merging (Sec. V-B).
    pub nth_lap: NthLapParams,
}

impl Default for MapperParams {
    fn default() -> Self {
        Self {
            alpha: 0.99,
            beta: 0.99,
            r_star: 0.5,
            odometry: OdometryModel::default(),
            eta: EtaWeighting::Paper,
            dof: ChiSquareDof::N,
            bpa: BpaReading::MassConserving,
            max_frame: 10,
            nth_lap: NthLapParams::default(),
        }
    }
}

/// A parameter is out of its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// `field` has `value`, which is not `expected`.
    #[error("mapper parameter `{field}` = {value} is invalid: expected {expected}")]
    OutOfRange {
        /// Dotted path of the field, e.g. `odometry.sigma_length`.
        field: &'static str,
        /// The offending value (integers are shown as floats).
        value: f64,
        /// The valid range.
        expected: &'static str,
    },
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            field,
            value,
            expected,
        })
    }
}

impl MapperParams {
    /// Checks every field; the first invalid one is reported.
    pub fn validate(&self) -> Result<(), ParamError> {
        let open01 = |v: f64| v > 0.0 && v < 1.0;
        check("alpha", self.alpha, open01(self.alpha), "0 < alpha < 1")?;
        check("beta", self.beta, open01(self.beta), "0 < beta < 1")?;
        check(
            "r_star",
            self.r_star,
            self.r_star > 0.0 && self.r_star <= 1e6,
            "a radius in (0, 1e6] metres",
        )?;
        let o = &self.odometry;
        check(
            "odometry.sigma_length",
            o.sigma_length,
            o.sigma_length > 0.0 && o.sigma_length <= 10.0,
            "a fraction in (0, 10] (σ̂ of eq. 7 must not vanish)",
        )?;
        check(
            "odometry.sigma_turn",
            o.sigma_turn,
            (0.0..=10.0).contains(&o.sigma_turn),
            "a fraction in [0, 10]",
        )?;
        check(
            "odometry.sigma_length_floor",
            o.sigma_length_floor,
            (0.0..=1e3).contains(&o.sigma_length_floor),
            "a length in [0, 1e3] metres",
        )?;
        check(
            "odometry.sigma_turn_floor",
            o.sigma_turn_floor,
            (0.0..=10.0).contains(&o.sigma_turn_floor),
            "an angle in [0, 10] radians",
        )?;
        if let Some(floor) = o.sigma_turn_floor_exterior {
            check(
                "odometry.sigma_turn_floor_exterior",
                floor,
                (0.0..=10.0).contains(&floor),
                "an angle in [0, 10] radians",
            )?;
        }
        check(
            "max_frame",
            self.max_frame as f64,
            (2..=MAX_FRAME).contains(&self.max_frame),
            "2 <= max_frame <= dempster::MAX_FRAME (20)",
        )?;
        let n = &self.nth_lap;
        check(
            "nth_lap.eta_max",
            n.eta_max,
            (0.0..=1.0).contains(&n.eta_max),
            "0 <= eta_max <= 1",
        )?;
        check(
            "nth_lap.min_phi",
            n.min_phi,
            (0.0..=1.0).contains(&n.min_phi),
            "0 <= min_phi <= 1",
        )?;
        check(
            "nth_lap.window",
            n.window as f64,
            (1..=64).contains(&n.window),
            "1 <= window <= 64",
        )?;
        check(
            "nth_lap.min_count",
            n.min_count as f64,
            n.min_count >= 1 && n.min_count <= n.window,
            "1 <= min_count <= window",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_the_papers() {
        let p = MapperParams::default();
        p.validate().unwrap();
        assert_eq!(p.alpha, 0.99);
        assert_eq!(p.beta, 0.99);
        assert_eq!(p.eta, EtaWeighting::Paper);
        assert_eq!(p.dof, ChiSquareDof::N);
    }

    #[test]
    fn invalid_fields_are_named() {
        let p = MapperParams {
            beta: 1.0,
            ..MapperParams::default()
        };
        match p.validate() {
            Err(ParamError::OutOfRange { field, .. }) => assert_eq!(field, "beta"),
            other => panic!("{other:?}"),
        }
        let mut p = MapperParams::default();
        p.odometry.sigma_length = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange {
                field: "odometry.sigma_length",
                ..
            })
        ));
        let p = MapperParams {
            max_frame: MAX_FRAME + 1,
            ..MapperParams::default()
        };
        assert!(p.validate().is_err());
        let mut p = MapperParams::default();
        p.nth_lap.min_count = p.nth_lap.window + 1;
        assert!(p.validate().is_err());
    }

    #[test]
    fn dof_variants() {
        assert_eq!(ChiSquareDof::N.degrees(3), 3.0);
        assert_eq!(ChiSquareDof::NMinusOne.degrees(3), 2.0);
        assert_eq!(ChiSquareDof::NMinusOne.degrees(1), 1.0);
    }

    #[test]
    fn readings_have_a_spelling_ron_can_write_bare() {
        let p: MapperParams =
            serde_json::from_str(r#"{"dof": "n_minus_one", "bpa": "mass_conserving"}"#).unwrap();
        assert_eq!(
            (p.dof, p.bpa),
            (ChiSquareDof::NMinusOne, BpaReading::MassConserving)
        );
        // Written out, they keep their kebab-case names.
        let json = serde_json::to_string(&p).unwrap();
        assert!(json.contains(r#""dof":"n-minus-one""#), "{json}");
    }
}
