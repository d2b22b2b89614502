//! Mean curvature vectors, Willmore energies and their exact gradients.
pub mod cotan_willmore;
pub mod mean_curvature;
pub mod willmore;
pub mod willmore_gradient;
