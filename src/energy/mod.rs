//! Mean curvature vectors, Willmore energies and their exact gradients.
