//! Fuzz target: [`vvl::fuzzing::profile`] must not panic on any bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = vvl::fuzzing::profile(data);
});
