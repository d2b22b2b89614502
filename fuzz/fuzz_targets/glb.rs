//! Fuzz `fair::io::gltf::read` from binary glTF seeds (the GLB container: header, JSON
//! and BIN chunks): no panic, no hang, bounded memory; a mesh it accepts passes
//! [`fair_fuzz::check`]. External buffer files resolve in an empty folder.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let base = fair_fuzz::empty_dir();
    if let Ok(mesh) = fair::io::gltf::read(data, "fuzz.glb", base) {
        fair_fuzz::check(&mesh, "fuzz.glb");
    }
});
