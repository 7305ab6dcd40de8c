#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| delmesh_fuzz::check(data, delmesh::io::Format::Off));
