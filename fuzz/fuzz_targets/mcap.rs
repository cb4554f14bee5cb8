#![no_main]
//! The MCAP (ROS 2) reader on arbitrary bytes.
use libfuzzer_sys::fuzz_target;
use sweeper_log::read::read_mcap_bytes;
use sweeper_log::ReadConfig;

fuzz_target!(|data: &[u8]| {
    let _ = read_mcap_bytes(data, &ReadConfig::default());
});
