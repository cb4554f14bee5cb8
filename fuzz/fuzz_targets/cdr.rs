#![no_main]
//! Every message decoder, in both byte layouts (ROS 1 and CDR), on arbitrary bytes.
use libfuzzer_sys::fuzz_target;
use sweeper_log::msg::*;
use sweeper_log::wire::WireReader;

fuzz_target!(|data: &[u8]| {
    for cdr in [false, true] {
        let r = || {
            if cdr {
                WireReader::cdr(data).ok()
            } else {
                Some(WireReader::ros1(data))
            }
        };
        if let Some(mut r) = r() {
            let _ = LaserScanMsg::decode(&mut r);
        }
        if let Some(mut r) = r() {
            let _ = OdometryMsg::decode(&mut r);
        }
        if let Some(mut r) = r() {
            let _ = decode_tf(&mut r);
        }
        if let Some(mut r) = r() {
            let _ = ImageMsg::decode(&mut r);
        }
        if let Some(mut r) = r() {
            let _ = CameraInfoMsg::decode(&mut r);
        }
        if let Some(mut r) = r() {
            let _ = OccupancyGridMsg::decode(&mut r);
        }
        if let Some(mut r) = r() {
            let _ = PathMsg::decode(&mut r);
        }
    }
});
