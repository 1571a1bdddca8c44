//! Feeds arbitrary bytes to the OBJ loader (from memory, no base directory, so no `.mtl` file is
//! ever opened). The loader must not panic, and any scene it returns must validate.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(loaded) = prism_io::obj::load_slice(data, None) {
        assert!(loaded.scene.validate().is_ok(), "the loader returned an invalid scene");
    }
});
