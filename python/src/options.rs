//! Keyword options, named as the command line's long options (`--smoothing-length` is
//! `smoothing_length`), into the library's settings with the command's defaults.

use fair::energy::willmore::MassKind;
use fair::flow::consistent_energy::FlowEnergyKind;
use fair::flow::{read_vertex_list, LinearSolver, Method};
use fair::holes::{FillOptions, HoleFairing, PinchedPolicy};
use fair::mesh::measures::MeshSize;
use fair::operators::laplacian::LaplacianKind;
use fair::operators::radius::{RadiusRule, ReferenceLength, DEFAULT_EXPONENT};
use fair::pipeline::{EnergySettings, FairSettings};
use pyo3::conversion::FromPyObjectOwned;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;
use std::time::Duration;

/// The options of `fair()` (those of `fair IN -o OUT` that decide the result).
pub const FAIR: &[&str] = &[
    "steps",
    "tau",
    "tol",
    "time_limit",
    "energy",
    "laplacian",
    "radius_exponent",
    "radius_scale",
    "reference_length",
    "mesh_size",
    "radius",
    "smoothing_length",
    "converge",
    "no_linear_step",
    "method",
    "fix",
    "region",
    "fixed_rings",
    "solver",
];

/// The options of `fill_holes()` (`fair IN -o OUT --fill-holes …`).
pub const FILL: &[&str] = &[
    "max_hole_edges",
    "keep_largest_boundary",
    "hole_fairing",
    "no_hole_continuation",
    "pinched",
    "time_limit",
];

/// The options of `energy()` (`fair energy …`).
pub const ENERGY: &[&str] = &[
    "laplacian",
    "radius_exponent",
    "radius_scale",
    "reference_length",
    "mesh_size",
    "radius",
    "mass",
    "heat_exponent",
    "heat_scale",
    "heat_t",
    "heat_match_hat",
    "repair",
];

/// The keyword options of one call, taken one by one; [`Kwargs::new`] refuses names the
/// call does not know.
pub struct Kwargs<'py> {
    dict: Option<Bound<'py, PyDict>>,
}

impl<'py> Kwargs<'py> {
    /// Check that every name in `dict` is one of `known` (`TypeError` otherwise).
    pub fn new(dict: Option<&Bound<'py, PyDict>>, known: &[&str], call: &str) -> PyResult<Self> {
        if let Some(d) = dict {
            for key in d.keys() {
                let key: String = key.extract()?;
                if !known.contains(&key.as_str()) {
                    return Err(PyTypeError::new_err(format!(
                        "{call}() got an unknown option '{key}' (options: {})",
                        known.join(", ")
                    )));
                }
            }
        }
        Ok(Kwargs {
            dict: dict.cloned(),
        })
    }

    fn raw(&self, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.dict {
            Some(d) => Ok(d.get_item(name)?.filter(|v| !v.is_none())),
            None => Ok(None),
        }
    }

    /// The value of `name`, if given (and not `None`).
    pub fn get<T: FromPyObjectOwned<'py>>(&self, name: &str) -> PyResult<Option<T>> {
        self.raw(name)?
            .map(|v| {
                v.extract::<T>().map_err(|e| {
                    let e: PyErr = e.into();
                    PyTypeError::new_err(format!("option '{name}': {e}"))
                })
            })
            .transpose()
    }

    /// A flag (`--converge`): false unless given true.
    pub fn flag(&self, name: &str) -> PyResult<bool> {
        Ok(self.get::<bool>(name)?.unwrap_or(false))
    }

    /// A value named on the command line (`--energy mixed`), one of `choices`.
    pub fn choice<T: Copy>(&self, name: &str, choices: &[(&str, T)]) -> PyResult<Option<T>> {
        let Some(text) = self.get::<String>(name)? else {
            return Ok(None);
        };
        choices
            .iter()
            .find(|(n, _)| *n == text)
            .map(|&(_, v)| Some(v))
            .ok_or_else(|| {
                let names: Vec<&str> = choices.iter().map(|(n, _)| *n).collect();
                PyValueError::new_err(format!(
                    "invalid value '{text}' for '--{}' (possible values: {})",
                    name.replace('_', "-"),
                    names.join(", ")
                ))
            })
    }

    /// True when any of `names` is given.
    fn any(&self, names: &[&str]) -> PyResult<bool> {
        for n in names {
            if self.raw(n)?.is_some() {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Refuse `name` together with any of `others`, as the command line does.
    fn conflict(&self, name: &str, others: &[&str]) -> PyResult<()> {
        if self.raw(name)?.is_some() && self.any(others)? {
            return Err(PyValueError::new_err(format!(
                "the argument '--{}' cannot be used with {}",
                name.replace('_', "-"),
                others
                    .iter()
                    .map(|o| format!("'--{}'", o.replace('_', "-")))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        Ok(())
    }

    /// `--time-limit SECONDS`, checked with the command line's message.
    pub fn time_limit(&self) -> PyResult<Option<Duration>> {
        match self.get::<f64>("time_limit")? {
            None => Ok(None),
            Some(t) if t.is_finite() && t > 0.0 => Ok(Duration::try_from_secs_f64(t).ok()),
            Some(t) => Err(PyValueError::new_err(format!(
                "--time-limit must be a positive number of seconds (got {t})"
            ))),
        }
    }

    /// The radius flags as the library's rule.
    pub fn radius(&self) -> PyResult<RadiusRule> {
        self.conflict(
            "radius",
            &[
                "radius_exponent",
                "radius_scale",
                "reference_length",
                "mesh_size",
            ],
        )?;
        if let Some(r) = self.get::<f64>("radius")? {
            return Ok(RadiusRule::Absolute(r));
        }
        let sizes = [MeshSize::EnclosingRadius, MeshSize::Circumradius].map(|k| (k.name(), k));
        Ok(RadiusRule::Scaled {
            exponent: self.get("radius_exponent")?.unwrap_or(DEFAULT_EXPONENT),
            scale: self.get("radius_scale")?.unwrap_or(1.0),
            reference_length: match self.get::<f64>("reference_length")? {
                Some(l) => ReferenceLength::Fixed(l),
                None => ReferenceLength::SphereEquivalent,
            },
            mesh_size: self.choice("mesh_size", &sizes)?.unwrap_or_default(),
        })
    }

    /// A vertex list option (`fix`, `region`): a file of indices as on the command line,
    /// or a sequence of indices.
    fn vertex_list(&self, name: &str, n: usize) -> PyResult<Option<Vec<usize>>> {
        let Some(value) = self.raw(name)? else {
            return Ok(None);
        };
        if value.is_instance_of::<PyString>() || value.hasattr("__fspath__")? {
            let path: PathBuf = value.extract()?;
            return read_vertex_list(&path, n)
                .map(Some)
                .map_err(crate::errors::to_py);
        }
        let list: Vec<i64> = value.extract().map_err(|e| {
            PyTypeError::new_err(format!(
                "option '{name}': a path or a sequence of indices: {e}"
            ))
        })?;
        list.iter()
            .map(|&v| {
                usize::try_from(v).map_err(|_| {
                    PyValueError::new_err(format!("{name}: vertex {v} is a negative index"))
                })
            })
            .collect::<PyResult<Vec<usize>>>()
            .map(Some)
    }
}

fn laplacian_choices() -> Vec<(&'static str, LaplacianKind)> {
    LaplacianKind::ALL.iter().map(|k| (k.name(), *k)).collect()
}

/// The settings of `fair()` for a mesh of `n` vertices.
pub fn fair_settings(kw: &Kwargs<'_>, n: usize) -> PyResult<FairSettings> {
    let d = FairSettings::default();
    let energies: Vec<(&str, FlowEnergyKind)> =
        FlowEnergyKind::ALL.iter().map(|k| (k.name(), *k)).collect();
    kw.conflict("smoothing_length", &["converge"])?;
    Ok(FairSettings {
        steps: kw.get("steps")?.unwrap_or(d.steps),
        tau: kw.get("tau")?.unwrap_or(d.tau),
        tol: kw.get("tol")?.unwrap_or(d.tol),
        time_limit: kw.time_limit()?,
        energy: kw.choice("energy", &energies)?,
        laplacian: kw
            .choice("laplacian", &laplacian_choices())?
            .unwrap_or(d.laplacian),
        radius: kw.radius()?,
        smoothing_length: kw.get("smoothing_length")?,
        converge: kw.flag("converge")?,
        no_linear_step: kw.flag("no_linear_step")?,
        method: kw.choice(
            "method",
            &[("implicit", Method::Implicit), ("lbfgs", Method::Lbfgs)],
        )?,
        fix: kw.vertex_list("fix", n)?,
        region: kw.vertex_list("region", n)?,
        fixed_rings: kw.get("fixed_rings")?.unwrap_or(d.fixed_rings),
        solver: kw.choice(
            "solver",
            &[
                LinearSolver::Auto,
                LinearSolver::Iterative,
                LinearSolver::DirectReuse,
                LinearSolver::Direct,
            ]
            .map(|s| (s.name(), s)),
        )?,
    })
}

/// The options of `fill_holes()`.
pub fn fill_options(kw: &Kwargs<'_>) -> PyResult<FillOptions> {
    let d = FillOptions::default();
    let fairings = [
        HoleFairing::Willmore,
        HoleFairing::WillmoreNormal,
        HoleFairing::Biharmonic,
        HoleFairing::Triharmonic,
        HoleFairing::None,
    ]
    .map(|f| (f.name(), f));
    Ok(FillOptions {
        max_hole_edges: kw.get("max_hole_edges")?,
        keep_largest_boundary: kw.flag("keep_largest_boundary")?,
        fairing: kw.choice("hole_fairing", &fairings)?.unwrap_or(d.fairing),
        implicit_continuation: !kw.flag("no_hole_continuation")?,
        pinched: kw
            .choice(
                "pinched",
                &[
                    ("split", PinchedPolicy::Split),
                    ("refuse", PinchedPolicy::Refuse),
                ],
            )?
            .unwrap_or(d.pinched),
        time_limit: kw.time_limit()?,
        ..d
    })
}

/// The settings of `energy()`, and whether to repair the mesh first (`repair`).
pub fn energy_settings(kw: &Kwargs<'_>) -> PyResult<(EnergySettings, bool)> {
    let d = EnergySettings::default();
    kw.conflict("heat_t", &["heat_exponent", "heat_scale"])?;
    kw.conflict("heat_match_hat", &["heat_exponent", "heat_scale", "heat_t"])?;
    let settings = EnergySettings {
        laplacian: kw
            .choice("laplacian", &laplacian_choices())?
            .unwrap_or(d.laplacian),
        radius: kw.radius()?,
        mass: kw
            .choice(
                "mass",
                &[
                    ("lumped", MassKind::Lumped),
                    ("consistent", MassKind::Consistent),
                ],
            )?
            .unwrap_or(d.mass),
        heat_exponent: kw.get("heat_exponent")?.unwrap_or(d.heat_exponent),
        heat_scale: kw.get("heat_scale")?.unwrap_or(d.heat_scale),
        heat_t: kw.get("heat_t")?,
        heat_match_hat: kw.flag("heat_match_hat")?,
    };
    Ok((settings, kw.flag("repair")?))
}
