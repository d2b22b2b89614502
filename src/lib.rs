//! # fair — consistent Willmore fairing and hole filling of triangle meshes
//!
//! The crate is layered the way the data flows:
//!
//! * [`mesh`]: the triangle mesh, its connectivity (half-edges, boundary loops,
//!   components), measures and validation;
//! * [`io`]: OBJ, PLY, OFF, STL and glTF/GLB readers and writers, chosen by extension,
//!   with atomic output;
//! * [`scenes`]: generators for test and example meshes (spheres, tori, noise, holes);
//! * [`operators`], [`energy`], [`flow`], [`holes`]: the Laplace–Beltrami operators of
//!   Hildebrandt & Polthier (2011), the Willmore energies and their gradients, the implicit
//!   Willmore flow, and the hole-filling pipeline;
//! * [`denoise`]: the default fairing of a scan: a noise gauge from the two Laplacians,
//!   bilateral normal filtering and a vertex update.

pub mod denoise;
pub mod energy;
pub mod error;
pub mod flow;
pub mod holes;
pub mod io;
pub mod mesh;
pub mod operators;
pub mod scenes;
pub mod util;

pub use error::{Error, Result};
pub use mesh::{TriMesh, Vec3};
