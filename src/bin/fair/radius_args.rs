//! The hat-radius options shared by `fair energy` and the flow: `r = c·ℓ·(h/ℓ)^α` or an
//! absolute radius. Flatten [`RadiusArgs`] into a command's arguments and call
//! [`RadiusArgs::rule`].

use clap::Args;
use fair::operators::radius::{RadiusRule, ReferenceLength};
use fair::Result;

/// Radius of the r-local hats: `r = c·ℓ·(h/ℓ)^α` (h = largest circumradius), or `--radius`.
#[derive(Args, Debug, Clone, PartialEq)]
pub struct RadiusArgs {
    /// Exponent α in r = c·ℓ·(h/ℓ)^α (1/3: the paper's rate-optimal choice for symmetric
    /// hats; 1/2: the general one).
    #[arg(long, value_name = "ALPHA", default_value_t = 1.0 / 3.0)]
    pub radius_exponent: f64,
    /// Factor c in r = c·ℓ·(h/ℓ)^α.
    #[arg(long, value_name = "C", default_value_t = 1.0)]
    pub radius_scale: f64,
    /// Reference length ℓ in r = c·ℓ·(h/ℓ)^α [default: √(area/4π) of the mesh, which makes
    /// the energy invariant under scaling; the paper uses 1].
    #[arg(long, value_name = "L")]
    pub reference_length: Option<f64>,
    /// Absolute hat radius, instead of the rule.
    #[arg(
        long,
        value_name = "R",
        conflicts_with_all = ["radius_exponent", "radius_scale", "reference_length"]
    )]
    pub radius: Option<f64>,
}

impl Default for RadiusArgs {
    fn default() -> Self {
        RadiusArgs {
            radius_exponent: 1.0 / 3.0,
            radius_scale: 1.0,
            reference_length: None,
            radius: None,
        }
    }
}

impl RadiusArgs {
    /// The library's radius rule, validated (bad values are [`fair::Error::BadInput`]).
    pub fn rule(&self) -> Result<RadiusRule> {
        let rule = match self.radius {
            Some(r) => RadiusRule::Absolute(r),
            None => RadiusRule::Scaled {
                exponent: self.radius_exponent,
                scale: self.radius_scale,
                reference_length: match self.reference_length {
                    Some(l) => ReferenceLength::Fixed(l),
                    None => ReferenceLength::SphereEquivalent,
                },
            },
        };
        rule.validate()?;
        Ok(rule)
    }
}
