#![no_main]
//! The ROS 1 bag container and message reader on arbitrary bytes.
use libfuzzer_sys::fuzz_target;
use sweeper_log::read::read_bag_bytes;
use sweeper_log::ReadConfig;

fuzz_target!(|data: &[u8]| {
    let _ = read_bag_bytes(data, &ReadConfig::default());
});
