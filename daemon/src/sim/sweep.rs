//! A weight sweep: one scheme's closed-loop run repeated for each value of one weight, to show
//! how the weight moves the robot between path tracking and data collection.

use serde::Serialize;
use thiserror::Error;

use crate::planner::settings::{WeightError, Weights};

/// Why a sweep specification cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SweepError {
    /// Not of the form `NAME=V1,V2,...`.
    #[error("sweep \"{0}\" is not of the form NAME=V1,V2,... (e.g. alpha2=0,1,5,20)")]
    Syntax(String),
    /// A value is not a number.
    #[error("sweep value \"{0}\" is not a number")]
    Value(String),
    /// The weight's name or a value is refused.
    #[error(transparent)]
    Weight(#[from] WeightError),
}

/// Which weight to sweep and over which values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSpec {
    /// The name as given (`alpha2`, `learning`, ...).
    pub name: String,
    /// The [`Weights`] field it sets.
    pub field: &'static str,
    /// The values, in the order given.
    pub values: Vec<f64>,
}

impl SweepSpec {
    /// Parses `NAME=V1,V2,...`; every value must be a finite weight `>= 0`.
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let (name, list) = text.split_once('=').ok_or_else(|| SweepError::Syntax(text.to_string()))?;
        let name = name.trim();
        let field = Weights::canonical_name(name)?;
        let mut values = Vec::new();
        for v in list.split(',') {
            let v = v.trim();
            if v.is_empty() {
                return Err(SweepError::Syntax(text.to_string()));
            }
            let x: f64 = v.parse().map_err(|_| SweepError::Value(v.to_string()))?;
            Weights::default().set(field, x)?;
            values.push(x);
        }
        Ok(Self { name: name.to_string(), field, values })
    }

    /// `weights` with the swept weight set to `value`.
    pub fn apply(&self, weights: &Weights, value: f64) -> Result<Weights, SweepError> {
        let mut w = *weights;
        w.set(self.field, value)?;
        Ok(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        let s = SweepSpec::parse("alpha2=0, 1,5,20").unwrap();
        assert_eq!((s.field, s.values.clone()), ("learning", vec![0.0, 1.0, 5.0, 20.0]));
        assert_eq!(s.apply(&Weights::default(), 5.0).unwrap().learning, 5.0);
        assert_eq!(SweepSpec::parse("rate=0.1").unwrap().field, "rate");
        assert!(matches!(SweepSpec::parse("alpha2"), Err(SweepError::Syntax(_))));
        assert!(matches!(SweepSpec::parse("alpha2=1,,2"), Err(SweepError::Syntax(_))));
        assert!(matches!(SweepSpec::parse("alpha2=one"), Err(SweepError::Value(_))));
        assert!(matches!(SweepSpec::parse("alpha9=1"), Err(SweepError::Weight(WeightError::Unknown(_)))));
        assert!(matches!(SweepSpec::parse("alpha1=-2"), Err(SweepError::Weight(WeightError::OutOfRange { .. }))));
    }
}
