//! What a flow minimises ([`FlowEnergy`]) and what it monitors ([`MonitorEnergy`]).
//!
//! Any energy with an exact gradient plugs into the implicit flow and into L-BFGS by
//! implementing [`FlowEnergy`]; [`WeightedSum`] combines several (e.g. the "mixed" energy
//! `W_cot + W_h`). The monitored figure (the consistent `W_h` of the `willmore_energy`
//! column) only needs a value: any closure `FnMut(&[Vec3]) -> f64` is a [`MonitorEnergy`].

use crate::energy::cotan_willmore::CotanWillmore;
use crate::Vec3;

/// An energy of the vertex positions with an exact gradient.
///
/// Implementations own their evaluation buffers (hence `&mut self`) and must not allocate
/// per call in their hot paths. Non-finite results are allowed (a flow rejects such a
/// trial); they must not panic on finite input.
pub trait FlowEnergy {
    /// Short name for logs and reports (e.g. `"cotan"`).
    fn name(&self) -> &str;

    /// Number of vertices the energy expects.
    fn num_vertices(&self) -> usize;

    /// The energy at positions `x` (`x.len() == num_vertices()`).
    fn value(&mut self, x: &[Vec3]) -> f64;

    /// The energy at `x`; its gradient ∂E/∂x is written to `gradient` (every entry
    /// overwritten).
    fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64;
}

impl FlowEnergy for CotanWillmore {
    fn name(&self) -> &str {
        "cotan"
    }

    fn num_vertices(&self) -> usize {
        CotanWillmore::num_vertices(self)
    }

    fn value(&mut self, x: &[Vec3]) -> f64 {
        CotanWillmore::value(self, x)
    }

    fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64 {
        CotanWillmore::value_and_gradient(self, x, gradient)
    }
}

impl<E: FlowEnergy + ?Sized> FlowEnergy for Box<E> {
    fn name(&self) -> &str {
        (**self).name()
    }

    fn num_vertices(&self) -> usize {
        (**self).num_vertices()
    }

    fn value(&mut self, x: &[Vec3]) -> f64 {
        (**self).value(x)
    }

    fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64 {
        (**self).value_and_gradient(x, gradient)
    }
}

/// `Σ_k c_k E_k`: a weighted sum of energies (for instance `W_cot + W_h`, the `mixed`
/// energy, once `W_h` has its gradient).
pub struct WeightedSum {
    name: String,
    parts: Vec<(f64, Box<dyn FlowEnergy>)>,
    scratch: Vec<Vec3>,
}

impl WeightedSum {
    /// The sum of `parts` (weight, energy); all must have the same number of vertices.
    /// Returns `None` when `parts` is empty or the vertex counts differ.
    pub fn new(name: impl Into<String>, parts: Vec<(f64, Box<dyn FlowEnergy>)>) -> Option<Self> {
        let n = parts.first()?.1.num_vertices();
        if parts.iter().any(|(_, e)| e.num_vertices() != n) {
            return None;
        }
        Some(WeightedSum {
            name: name.into(),
            parts,
            scratch: vec![Vec3::zeros(); n],
        })
    }
}

impl FlowEnergy for WeightedSum {
    fn name(&self) -> &str {
        &self.name
    }

    fn num_vertices(&self) -> usize {
        self.scratch.len()
    }

    fn value(&mut self, x: &[Vec3]) -> f64 {
        self.parts.iter_mut().map(|(c, e)| *c * e.value(x)).sum()
    }

    fn value_and_gradient(&mut self, x: &[Vec3], gradient: &mut [Vec3]) -> f64 {
        gradient.iter_mut().for_each(|g| *g = Vec3::zeros());
        let mut total = 0.0;
        for (c, e) in &mut self.parts {
            total += *c * e.value_and_gradient(x, &mut self.scratch);
            for (g, s) in gradient.iter_mut().zip(&self.scratch) {
                *g += s * *c;
            }
        }
        total
    }
}

/// The monitored energy of the `willmore_energy` column: a value only, evaluated once per
/// accepted step (and at the start).
///
/// This is the hook for the consistent `W_h` of the operators issue: pass a closure that
/// evaluates it, e.g. `|x: &[Vec3]| w_h.value(x)`. Until `W_h` is available the command line
/// monitors `W_cot` through the same hook.
pub trait MonitorEnergy {
    /// The monitored energy at positions `x`.
    fn value(&mut self, x: &[Vec3]) -> f64;
}

impl<F: FnMut(&[Vec3]) -> f64> MonitorEnergy for F {
    fn value(&mut self, x: &[Vec3]) -> f64 {
        self(x)
    }
}
