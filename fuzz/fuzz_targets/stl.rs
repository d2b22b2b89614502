//! Fuzz `fair::io::stl::read`: no panic, no hang, bounded memory; a mesh it accepts
//! passes [`fair_fuzz::check`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = fair::io::stl::read(data, "fuzz.stl") {
        fair_fuzz::check(&mesh, "fuzz.stl");
    }
});
