//! Hole filling: boundary loops → Liepa triangulation → refinement → fairing (DESIGN §5).
//!
//! The pipeline, [`fill_holes`], works hole by hole and only ever touches a hole's patch
//! and the few rings of the surrounding mesh that its fairing energy needs:
//!
//! 1. [`loops`]: boundary loops from [`links::HoleLinks`] (the faces around each vertex and
//!    the boundary half-edges, built once in O(faces); no full topology), which of them to
//!    fill (all by default, at most `max_hole_edges` edges, optionally leaving the largest
//!    boundary of each component open), and pinched boundary vertices (split into one copy
//!    per face fan, or refused with the offending vertex named).
//! 2. [`triangulate`]: Liepa's (2003) dynamic program minimising the largest dihedral
//!    angle, then the area — O(k³) in the loop length k — and above a threshold a recursive
//!    split of the loop along short chords, so a 5,000-edge hole triangulates in well under
//!    a second. The patch never duplicates an existing edge or face, and its faces are
//!    oriented consistently with the mesh.
//! 3. [`refine`]: Liepa's density control (centroid splits with angle-improving flips) to
//!    the edge length of the surrounding mesh (sizes growing away from the loop on holes
//!    a uniform refinement would give thousands of vertices), then isotropic remeshing restricted to the
//!    patch (split, collapse, flip, tangential smoothing). The loop's edges and vertices are
//!    never changed.
//! 4. [`fair_patch`]: the new vertices are free, all others held, on a local submesh (the
//!    patch plus the rings of held mesh faces the fairing's operator needs: two for the
//!    bi-Laplacian and the cotan energy, three for the tri-Laplacian); the result is
//!    written back. Existing vertices stay bitwise unchanged and in order; new vertices are
//!    appended. The default fairing is the linear tri-Laplacian `(S M⁻¹ S M⁻¹ S) x = 0`
//!    (G²: it continues the surrounding curvature), the closest to the removed surface and
//!    the fastest on the real-mesh benchmark (`examples/holes_real.rs`, docs/holes.md);
//!    the cotan Willmore flow ([`crate::flow::fair`], from the linear solution, falling back
//!    to normal-only motion where free tangential motion degenerates triangles) is the most
//!    accurate on spheres and tori; the bi-Laplacian is the classical baseline. The faired
//!    triharmonic fill's new vertices are then projected onto the implicit continuation of
//!    the surrounding surface ([`continuation`]: a cubic radial basis function with a
//!    quadratic part, fitted to up to three rings around the loop and their normals),
//!    unless that fails, folds a face, raises the patch's energy or leaves a smaller angle
//!    below 20° than the linear fill. The faired
//!    patch then gets angle-improving flips, and the new vertices of triangles still below
//!    20° are smoothed within their tangent planes. Holes whose uniform refinement would
//!    add thousands of vertices get sizes graded away from the loop and two remeshing
//!    rounds.
//! 5. [`fill`]: the whole pipeline with a per-hole report. The mesh's connectivity is built
//!    once (and patched around the split vertices after splitting pinched ones); holes are
//!    independent and filled in parallel (rayon), each touching only its own neighbourhood.

pub mod continuation;
pub mod delaunay;
mod dense;
mod dp;
pub mod fair_patch;
pub mod fill;
pub mod links;
pub mod loops;
pub mod refine;
mod size_field;
pub mod triangulate;

pub use fair_patch::{
    FairingOutcome, HoleFairing, PatchFlowOptions, PatchLaplacian, PatchMass, PolyharmonicOperator,
};
pub use fill::{fill_holes, FillOptions, FillReport, HoleReport, HoleStatus};
pub use loops::PinchedPolicy;
