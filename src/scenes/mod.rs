//! Generators for test, example and benchmark meshes: icospheres, UV spheres, tori of
//! revolution (optionally jittered), seeded noise, and meshes with holes cut out; and the
//! quad-grid triangulation they share ([`grid_faces`], [`split_quad`]).

mod grid;
mod holes;
mod noise;
mod sphere;
mod torus;

pub use grid::{grid_faces, split_quad};
pub use holes::{random_patch, remove_caps, sphere_without_cap, torus_with_hole};
pub use noise::{add_noise, NoiseKind};
pub use sphere::{icosphere, icosphere_level_for_vertices, jittered_icosphere, uv_sphere};
pub use torus::{torus, torus_mean_curvature, torus_point, TorusParams};
