//! Feeds arbitrary bytes to the OBJ loader from memory: the bytes up to the first NUL are the
//! OBJ, the bytes after it the `.mtl` library returned for every `mtllib` name (none without a
//! NUL), so no file is ever opened. The loader must not panic, and any scene it returns must
//! validate.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(at) => (&data[..at], Some(&data[at + 1..])),
        None => (data, None),
    };
    let read = |_: &std::path::Path| match mtl {
        Some(mtl) => Ok(mtl.to_vec()),
        None => Err(std::io::ErrorKind::NotFound.into()),
    };
    if let Ok(loaded) = prism_io::obj::load_slice_with(obj, read) {
        assert!(loaded.scene.validate().is_ok(), "the loader returned an invalid scene");
    }
});
