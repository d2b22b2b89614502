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
//!   bilateral normal filtering and a vertex update;
//! * [`pipeline`]: the command line's operations on a mesh in memory (its options, its
//!   runs, its `--json` reports), shared by the command, `fair batch` and the Python package.
//!
//! ## Example
//!
//! Generate a noisy icosphere (or read a file with [`io::read_mesh`]), fair it with every
//! default, and compare the consistent Willmore energy `W_h` before and after (4π for a
//! round sphere):
//!
//! ```
//! use fair::energy::willmore::{willmore_energy, WillmoreOptions};
//! use fair::operators::laplacian::LaplacianKind;
//! use fair::scenes::{add_noise, icosphere, NoiseKind};
//!
//! # fn main() -> fair::Result<()> {
//! let mut mesh = icosphere(3);
//! add_noise(&mut mesh, 0.01, NoiseKind::Radial, 1);
//! let options = WillmoreOptions::new(LaplacianKind::Hp);
//! let before = willmore_energy(&mesh, &options)?.energy;
//!
//! let report = fair::flow::fair_default(&mut mesh)?; // vertices move, faces stay
//! let after = willmore_energy(&mesh, &options)?.energy;
//! println!(
//!     "W_h {before:.4} -> {after:.4} (4π = {:.4}) in {} steps",
//!     4.0 * std::f64::consts::PI,
//!     report.steps
//! );
//! assert!(report.final_energy < report.initial_energy);
//! assert!((after - 4.0 * std::f64::consts::PI).abs() < (before - 4.0 * std::f64::consts::PI).abs());
//! // fair::io::write_mesh(std::path::Path::new("faired.obj"), &mesh)?;
//! # Ok(())
//! # }
//! ```

#![deny(missing_docs)]

pub mod denoise;
pub mod energy;
pub mod error;
pub mod flow;
pub mod holes;
pub mod io;
pub mod mesh;
pub mod operators;
pub mod pipeline;
pub mod render;
pub mod scenes;
pub mod util;

pub use error::{Error, Result};
pub use mesh::{TriMesh, Vec3};
