//! Discrete operators on triangle meshes: the cotan stiffness matrix S, lumped and
//! consistent mass, the r-local hat functions Φ with their spatial index, and the
//! Laplace–Beltrami operators built from them (Hildebrandt–Polthier `−ΦS` and its
//! symmetric variant, cotan `−M⁻¹S`, the Belkin–Sun–Wang mesh Laplacian).

pub mod belkin;
pub mod boundary;
pub mod cotan;
pub mod grid;
pub mod hats;
pub mod intrinsic_delaunay;
pub mod laplacian;
pub mod mass;
pub mod radius;
pub mod sparse;

pub use belkin::{BelkinOperator, HeatTime};
pub use boundary::boundary_vertices;
pub use cotan::{cotan_stiffness, cotan_stiffness_with_boundary, CotanStiffness};
pub use hats::{HatNeighbourhoods, HatNormalisers, HatOperator, HatSample};
pub use intrinsic_delaunay::intrinsic_delaunay_laplacian;
pub use laplacian::{Laplacian, LaplacianKind, LaplacianOptions};
pub use mass::{consistent_mass, lumped_mass};
pub use radius::{RadiusRule, ReferenceLength};
pub use sparse::CsrMatrix;
