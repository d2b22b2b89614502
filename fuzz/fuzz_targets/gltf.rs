//! Fuzz `fair::io::gltf::read` from `.gltf` JSON seeds (base64 `data:` URIs, external
//! file references): no panic, no hang, bounded memory; a mesh it accepts passes
//! [`fair_fuzz::check`]. External buffer files resolve in an empty folder.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let base = fair_fuzz::empty_dir();
    if let Ok(mesh) = fair::io::gltf::read(data, "fuzz.gltf", base) {
        fair_fuzz::check(&mesh, "fuzz.gltf");
    }
});
