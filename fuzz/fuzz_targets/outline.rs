//! Fuzz target: [`vvl::fuzzing::outline`] must not panic on any bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = vvl::fuzzing::outline(data);
});
