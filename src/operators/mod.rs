//! Discrete operators on triangle meshes: the cotan stiffness matrix S, lumped and
//! consistent mass, and (see the submodules) the r-local hat functions Φ and the
//! Laplace–Beltrami operators built from them.

pub mod cotan;
pub mod mass;
pub mod sparse;

pub use cotan::{cotan_stiffness, CotanStiffness};
pub use mass::{consistent_mass, lumped_mass};
pub use sparse::CsrMatrix;
