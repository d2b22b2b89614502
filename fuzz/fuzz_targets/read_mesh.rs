//! Fuzz `fair::io::read_mesh` (extension dispatch, empty-file check, reader, validation):
//! the first byte picks the extension, the rest is the file. No panic, no hang, bounded
//! memory; a mesh it accepts passes [`fair_fuzz::check`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, body)) = data.split_first() else {
        return;
    };
    let ext = fair_fuzz::EXTENSIONS[pick as usize % fair_fuzz::EXTENSIONS.len()];
    let path = fair_fuzz::input_file(ext, body);
    if let Ok(read) = fair::io::read_mesh(&path) {
        fair_fuzz::check(&read.mesh, &path.display().to_string());
    }
});
