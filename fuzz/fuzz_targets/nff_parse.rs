//! `scene::nff::parse` on arbitrary text: never a panic, and an error's line
//! (when it has one) lies within the text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use wavetrace::scene::nff;

fn check(text: &str) {
    if let Err(e) = nff::parse(text, Path::new("fuzz.nff")) {
        let lines = text.bytes().filter(|&b| b == b'\n').count() + 1;
        if let Some(l) = e.line {
            assert!((1..=lines).contains(&l), "line {l} outside 1..={lines}: {e}");
        }
        assert!(!e.message.is_empty());
    }
}

fuzz_target!(|data: &[u8]| {
    match std::str::from_utf8(data) {
        Ok(text) => check(text),
        Err(_) => check(&String::from_utf8_lossy(data)),
    }
});
