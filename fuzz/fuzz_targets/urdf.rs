//! The URDF loader and model builder on arbitrary text: an error or a model, never a panic,
//! a hang or an unbounded allocation.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = boomlab::model::urdf::load_str(text, std::path::Path::new("fuzz.urdf"));
    }
});
