//! The options of `fair IN -o OUT` as plain data ([`FairSettings`]), with the command's
//! defaults and its checks, and of `fair energy` ([`EnergySettings`]).

use crate::energy::willmore::{MassKind, WillmoreOptions};
use crate::flow::consistent_energy::FlowEnergyKind;
use crate::flow::fairing::DEFAULT_SMOOTHING_LENGTH;
use crate::flow::{LinearSolver, Method};
use crate::operators::belkin::HeatTime;
use crate::operators::laplacian::{LaplacianKind, LaplacianOptions};
use crate::operators::radius::{RadiusRule, ReferenceLength};
use crate::{Error, Result};
use std::time::Duration;

/// The options of the default command `fair IN -o OUT` that decide the result, named and
/// defaulted as on the command line (`--steps` is `steps`, `--hole-fairing` is
/// `hole_fairing`, …). Without any Willmore-flow option ([`FairSettings::runs_flow`]) the
/// mesh is denoised.
#[derive(Clone, Debug, PartialEq)]
pub struct FairSettings {
    /// `--steps N`: maximum number of steps (default 200).
    pub steps: usize,
    /// `--tau T`: initial time step in units of ē⁴ (default 1).
    pub tau: f64,
    /// `--tol TOL`: relative energy decrease that stops a converging run (default 1e-6).
    pub tol: f64,
    /// `--time-limit SECONDS`, from the start of the work.
    pub time_limit: Option<Duration>,
    /// `--energy`: the minimised energy (cotan when `None`; giving it runs the flow).
    pub energy: Option<FlowEnergyKind>,
    /// `--laplacian`: the operator of the monitored W_h (default hp).
    pub laplacian: LaplacianKind,
    /// The radius flags (`--radius-exponent`, `--radius-scale`, `--reference-length`,
    /// `--radius`).
    pub radius: RadiusRule,
    /// `--smoothing-length L` (bounded flow).
    pub smoothing_length: Option<f64>,
    /// `--converge`.
    pub converge: bool,
    /// `--no-linear-step`.
    pub no_linear_step: bool,
    /// `--method` (implicit when `None`; giving it runs the flow).
    pub method: Option<Method>,
    /// `--fix`: the vertices to hold (the list the file holds).
    pub fix: Option<Vec<usize>>,
    /// `--region`: the free vertices; every other vertex is held.
    pub region: Option<Vec<usize>>,
    /// `--fixed-rings K`: rings held next to the boundary.
    pub fixed_rings: usize,
    /// `--solver`: how the implicit flow solves its step systems (auto when `None`;
    /// giving it runs the flow).
    pub solver: Option<LinearSolver>,
}

impl Default for FairSettings {
    /// The command line's defaults.
    fn default() -> Self {
        FairSettings {
            steps: 200,
            tau: 1.0,
            tol: 1e-6,
            time_limit: None,
            energy: None,
            laplacian: LaplacianKind::Hp,
            radius: RadiusRule::default(),
            smoothing_length: None,
            converge: false,
            no_linear_step: false,
            method: None,
            fix: None,
            region: None,
            fixed_rings: 0,
            solver: None,
        }
    }
}

impl FairSettings {
    /// True when an option of the Willmore flow is given: the flow runs instead of the
    /// denoiser.
    pub fn runs_flow(&self) -> bool {
        self.smoothing_length.is_some()
            || self.converge
            || self.fix.is_some()
            || self.region.is_some()
            || self.energy.is_some()
            || self.method.is_some()
            || self.solver.is_some()
            || self.no_linear_step
    }

    /// The flow energy (cotan unless `energy` is given).
    pub fn energy_kind(&self) -> FlowEnergyKind {
        self.energy.unwrap_or(FlowEnergyKind::Cotan)
    }

    /// The smoothing length a bounded flow uses (the given one or the default).
    pub fn smoothing_length_or_default(&self) -> f64 {
        self.smoothing_length.unwrap_or(DEFAULT_SMOOTHING_LENGTH)
    }

    /// The command line's checks of these values, with its messages
    /// ([`Error::BadInput`]).
    pub fn validate(&self) -> Result<()> {
        if !(self.tau.is_finite() && self.tau > 0.0) {
            return Err(Error::BadInput(format!(
                "--tau must be positive (got {})",
                self.tau
            )));
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(Error::BadInput(format!(
                "--tol must be non-negative (got {})",
                self.tol
            )));
        }
        if let Some(l) = self.smoothing_length {
            if !(l.is_finite() && l > 0.0) {
                return Err(Error::BadInput(format!(
                    "--smoothing-length must be positive (got {l})"
                )));
            }
        }
        if self.smoothing_length.is_some() && self.converge {
            return Err(Error::BadInput(
                "--smoothing-length and --converge cannot be used together".into(),
            ));
        }
        self.radius.validate()?;
        let kind = self.energy_kind();
        if kind != FlowEnergyKind::Cotan && !self.laplacian.uses_hats() {
            return Err(Error::BadInput(format!(
                "--energy {} minimises the consistent W_h, which needs --laplacian hp or hp-sym",
                kind.name()
            )));
        }
        Ok(())
    }
}

/// The radius rule as a JSON object (`{"exponent", "scale", "reference_length",
/// "mesh_size"}` or `{"absolute"}`), as the reports print it (`radius_rule`).
pub fn describe_radius(rule: &RadiusRule) -> serde_json::Value {
    match rule {
        RadiusRule::Absolute(r) => serde_json::json!({ "absolute": r }),
        RadiusRule::Scaled {
            exponent,
            scale,
            reference_length,
            mesh_size,
        } => serde_json::json!({
            "exponent": exponent,
            "scale": scale,
            "reference_length": match reference_length {
                ReferenceLength::Fixed(l) => serde_json::json!(l),
                ReferenceLength::SphereEquivalent => serde_json::json!("sqrt(area/4pi)"),
            },
            "mesh_size": mesh_size.name(),
        }),
    }
}

/// The options of `fair energy` that decide its figures, named and defaulted as on the
/// command line.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergySettings {
    /// `--laplacian` (default hp).
    pub laplacian: LaplacianKind,
    /// The radius flags.
    pub radius: RadiusRule,
    /// `--mass` (default lumped).
    pub mass: MassKind,
    /// `--heat-exponent BETA` (Belkin; default 0.4).
    pub heat_exponent: f64,
    /// `--heat-scale C` (Belkin; default 1).
    pub heat_scale: f64,
    /// `--heat-t T` (Belkin: an absolute heat parameter).
    pub heat_t: Option<f64>,
    /// `--heat-match-hat` (Belkin: t = 0.075·r²).
    pub heat_match_hat: bool,
}

impl Default for EnergySettings {
    /// The command line's defaults.
    fn default() -> Self {
        EnergySettings {
            laplacian: LaplacianKind::Hp,
            radius: RadiusRule::default(),
            mass: MassKind::Lumped,
            heat_exponent: 0.4,
            heat_scale: 1.0,
            heat_t: None,
            heat_match_hat: false,
        }
    }
}

impl EnergySettings {
    /// The library options, validated with the command line's messages.
    pub fn options(&self) -> Result<WillmoreOptions> {
        self.radius.validate()?;
        let heat = match self.heat_t {
            Some(t) => HeatTime::Absolute(t),
            None if self.heat_match_hat => HeatTime::MatchHat,
            None => HeatTime::Scaled {
                exponent: self.heat_exponent,
                scale: self.heat_scale,
                reference_length: match self.radius {
                    RadiusRule::Scaled {
                        reference_length, ..
                    } => reference_length,
                    RadiusRule::Absolute(_) => ReferenceLength::SphereEquivalent,
                },
            },
        };
        if let HeatTime::Absolute(t) = heat {
            if !(t > 0.0 && t.is_finite()) {
                return Err(Error::BadInput(format!(
                    "--heat-t must be positive and finite, got {t}"
                )));
            }
        }
        if !(self.heat_scale > 0.0 && self.heat_scale.is_finite() && self.heat_exponent.is_finite())
        {
            return Err(Error::BadInput(
                "--heat-scale must be positive and --heat-exponent finite".into(),
            ));
        }
        Ok(WillmoreOptions {
            laplacian: LaplacianOptions {
                kind: self.laplacian,
                radius: self.radius,
                heat,
            },
            mass: self.mass,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_denoise_and_flow_options_select_the_flow() {
        let s = FairSettings::default();
        assert!(!s.runs_flow());
        s.validate().unwrap();
        let flows = [
            FairSettings {
                converge: true,
                ..FairSettings::default()
            },
            FairSettings {
                fix: Some(vec![]),
                ..FairSettings::default()
            },
            FairSettings {
                method: Some(Method::Lbfgs),
                ..FairSettings::default()
            },
        ];
        assert!(flows.iter().all(FairSettings::runs_flow));
    }

    #[test]
    fn bad_values_fail_with_the_command_line_message() {
        let bad = FairSettings {
            tau: -1.0,
            ..FairSettings::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "--tau must be positive (got -1)"
        );
        let bad = FairSettings {
            energy: Some(FlowEnergyKind::Hp),
            laplacian: LaplacianKind::Cotan,
            ..FairSettings::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("--laplacian hp"));
        let bad = EnergySettings {
            heat_t: Some(0.0),
            ..EnergySettings::default()
        };
        assert!(bad.options().is_err());
    }

    #[test]
    fn radius_rule_is_described_like_the_reports() {
        let d = describe_radius(&RadiusRule::default());
        assert_eq!(d["reference_length"], "sqrt(area/4pi)");
        assert_eq!(d["scale"], 1.0);
        assert_eq!(describe_radius(&RadiusRule::Absolute(0.5))["absolute"], 0.5);
    }
}
