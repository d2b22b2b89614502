//! The hat-radius options shared by `fair energy` and the flow: `r = c·ℓ·(h/ℓ)^α` or an
//! absolute radius. Flatten [`RadiusArgs`] into a command's arguments and call
//! [`RadiusArgs::rule`].

use clap::Args;
use fair::mesh::measures::MeshSize;
use fair::operators::radius::{RadiusRule, ReferenceLength, DEFAULT_EXPONENT};
use fair::Result;

/// Which triangle size the mesh size h is the largest of.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshSizeArg {
    /// The smallest enclosing circle's radius: the circumradius of acute triangles, half the
    /// longest edge of obtuse ones (one flat sliver cannot set h).
    EnclosingRadius,
    /// The circumradius: the paper's definition (one flat sliver can make h as large as the
    /// mesh).
    Circumradius,
}

impl From<MeshSizeArg> for MeshSize {
    fn from(k: MeshSizeArg) -> Self {
        match k {
            MeshSizeArg::EnclosingRadius => MeshSize::EnclosingRadius,
            MeshSizeArg::Circumradius => MeshSize::Circumradius,
        }
    }
}

/// Radius of the r-local hats: `r = c·ℓ·(h/ℓ)^α` (h = largest enclosing radius by default),
/// or `--radius`.
#[derive(Args, Debug, Clone, PartialEq)]
pub struct RadiusArgs {
    /// Exponent α in r = c·ℓ·(h/ℓ)^α (1/2: the general rate, measured the more accurate and
    /// 5× cheaper; 1/3: the paper's rate-optimal choice for symmetric hats).
    #[arg(long, value_name = "ALPHA", default_value_t = DEFAULT_EXPONENT)]
    pub radius_exponent: f64,
    /// Factor c in r = c·ℓ·(h/ℓ)^α.
    #[arg(long, value_name = "C", default_value_t = 1.0)]
    pub radius_scale: f64,
    /// Reference length ℓ in r = c·ℓ·(h/ℓ)^α [default: √(area/4π) of the mesh, which makes
    /// the energy invariant under scaling; the paper uses 1].
    #[arg(long, value_name = "L")]
    pub reference_length: Option<f64>,
    /// The mesh size h in the rule: the largest enclosing radius of the triangles, or the
    /// paper's largest circumradius.
    #[arg(long, value_enum, value_name = "H", default_value = "enclosing-radius")]
    pub mesh_size: MeshSizeArg,
    /// Absolute hat radius, instead of the rule.
    #[arg(
        long,
        value_name = "R",
        conflicts_with_all = ["radius_exponent", "radius_scale", "reference_length", "mesh_size"]
    )]
    pub radius: Option<f64>,
}

impl Default for RadiusArgs {
    fn default() -> Self {
        RadiusArgs {
            radius_exponent: DEFAULT_EXPONENT,
            radius_scale: 1.0,
            reference_length: None,
            mesh_size: MeshSizeArg::EnclosingRadius,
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
                mesh_size: self.mesh_size.into(),
            },
        };
        rule.validate()?;
        Ok(rule)
    }

    /// The rule as a JSON object (`{"exponent", "scale", "reference_length", "mesh_size"}` or
    /// `{"absolute"}`), for reports.
    #[allow(dead_code)]
    pub fn describe(&self) -> serde_json::Value {
        match self.radius {
            Some(r) => serde_json::json!({ "absolute": r }),
            None => serde_json::json!({
                "exponent": self.radius_exponent,
                "scale": self.radius_scale,
                "reference_length": match self.reference_length {
                    Some(l) => serde_json::json!(l),
                    None => serde_json::json!("sqrt(area/4pi)"),
                },
                "mesh_size": MeshSize::from(self.mesh_size).name(),
            }),
        }
    }
}
