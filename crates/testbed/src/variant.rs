//! Named variants of the mapper: the readings of the paper that a run can select
//! (algorithm-notes.md) — the η weighting of Algorithm 1, the χ² degrees of freedom of eq. 8, and
//! Algorithm 1's printed (non-mass-conserving) steps.
//! Every result records the variant it was obtained with.

use mapper::{BpaReading, ChiSquareDof, EtaWeighting, MapperParams};
use serde::{Deserialize, Serialize};

/// A name that is no [`Variant`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown variant {given:?}; expected one of {}",
    Variant::ALL.map(Variant::name).join(", ")
)]
pub struct UnknownVariant {
    /// The name given.
    pub given: String,
}

/// A named combination of the mapper's algorithmic variants. Serialised by its [`name`](Self::name),
/// so a sweep's JSON spells it as its CSV, its table and the command line do; the kebab-case form
/// older outputs wrote (`n-minus-one`) is still read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// As printed: η weighted by Φ_i, n degrees of freedom.
    Paper,
    /// η as the PIC of the renormalised Φ_i / p_A, n degrees of freedom.
    Renormalised,
    /// As printed, but n − 1 degrees of freedom (ℓ̂ is the sample mean).
    #[serde(rename = "n-minus-1", alias = "n-minus-one")]
    NMinusOne,
    /// Renormalised η and n − 1 degrees of freedom.
    #[serde(rename = "renormalised-n-minus-1", alias = "renormalised-n-minus-one")]
    RenormalisedNMinusOne,
    /// Algorithm 1 exactly as printed (t_i = max(1, Σ η_A), Φ_i ← t_i Φ_i), divided by its total;
    /// printed η weighting, n degrees of freedom.
    PrintedBpa,
    /// Algorithm 1 as printed (as `PrintedBpa`) with n − 1 degrees of freedom.
    #[serde(rename = "printed-bpa-n-minus-1", alias = "printed-bpa-n-minus-one")]
    PrintedBpaNMinusOne,
}

impl std::str::FromStr for Variant {
    type Err = UnknownVariant;

    fn from_str(name: &str) -> Result<Self, UnknownVariant> {
        Variant::parse(name)
    }
}

impl Variant {
    /// Every variant, in a fixed order.
    pub const ALL: [Variant; 6] = [
        Variant::Paper,
        Variant::Renormalised,
        Variant::NMinusOne,
        Variant::RenormalisedNMinusOne,
        Variant::PrintedBpa,
        Variant::PrintedBpaNMinusOne,
    ];

    /// The variant's name as used on the command line and in outputs.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Renormalised => "renormalised",
            Variant::NMinusOne => "n-minus-1",
            Variant::RenormalisedNMinusOne => "renormalised-n-minus-1",
            Variant::PrintedBpa => "printed-bpa",
            Variant::PrintedBpaNMinusOne => "printed-bpa-n-minus-1",
        }
    }

    /// Parse a variant name: as above, or as older JSON outputs spelt it (`n-minus-one` for
    /// `n-minus-1`), so a name copied from an old result file works. Also `str::parse`.
    pub fn parse(name: &str) -> Result<Variant, UnknownVariant> {
        let spelled = name.replace("n-minus-one", "n-minus-1");
        Variant::ALL
            .into_iter()
            .find(|v| v.name() == spelled)
            .ok_or_else(|| UnknownVariant {
                given: name.to_owned(),
            })
    }

    /// Apply the variant to a set of mapper parameters.
    #[must_use]
    pub fn apply(self, mut params: MapperParams) -> MapperParams {
        use BpaReading::{MassConserving, Printed};
        let (eta, dof, bpa) = match self {
            Variant::Paper => (EtaWeighting::Paper, ChiSquareDof::N, MassConserving),
            Variant::Renormalised => (EtaWeighting::Renormalised, ChiSquareDof::N, MassConserving),
            Variant::NMinusOne => (EtaWeighting::Paper, ChiSquareDof::NMinusOne, MassConserving),
            Variant::RenormalisedNMinusOne => (
                EtaWeighting::Renormalised,
                ChiSquareDof::NMinusOne,
                MassConserving,
            ),
            Variant::PrintedBpa => (EtaWeighting::Paper, ChiSquareDof::N, Printed),
            Variant::PrintedBpaNMinusOne => (EtaWeighting::Paper, ChiSquareDof::NMinusOne, Printed),
        };
        params.eta = eta;
        params.dof = dof;
        params.bpa = bpa;
        params
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for v in Variant::ALL {
            assert_eq!(Variant::parse(v.name()), Ok(v));
            // JSON spells it as the name; the older …-n-minus-one is accepted too.
            let json = serde_json::to_string(&v).unwrap();
            assert_eq!(json.trim_matches('"'), v.name());
            let old = v.name().replace("n-minus-1", "n-minus-one");
            assert_eq!(Variant::parse(&old), Ok(v));
            assert_eq!(serde_json::from_str(&format!("\"{old}\"")).ok(), Some(v));
        }
        assert!(Variant::parse("bogus")
            .unwrap_err()
            .to_string()
            .contains("paper"));
    }

    #[test]
    fn paper_variant_is_the_default_reading() {
        let p = Variant::Paper.apply(MapperParams::default());
        assert_eq!(p, MapperParams::default());
        let r = Variant::RenormalisedNMinusOne.apply(MapperParams::default());
        assert_eq!(r.eta, EtaWeighting::Renormalised);
        assert_eq!(r.dof, ChiSquareDof::NMinusOne);
        let b = Variant::PrintedBpa.apply(MapperParams::default());
        assert_eq!(b.bpa, BpaReading::Printed);
        assert_eq!((b.eta, b.dof), (EtaWeighting::Paper, ChiSquareDof::N));
        let bn = Variant::PrintedBpaNMinusOne.apply(MapperParams::default());
        assert_eq!(
            (bn.bpa, bn.dof),
            (BpaReading::Printed, ChiSquareDof::NMinusOne)
        );
    }
}
