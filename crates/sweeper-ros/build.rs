//! Generates the Rust types of the ROS 1 messages under `msg/` (copies of
//! the standard definitions, see msg/README.md) with roslibrust's code
//! generator, so the crate builds without a ROS install.

use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("msg");
    println!("cargo:rerun-if-changed={}", dir.display());
    let (tokens, deps) =
        roslibrust_codegen::find_and_generate_ros_messages_without_ros_package_path(vec![
            dir.clone()
        ])
        .unwrap_or_else(|e| panic!("generating ROS messages from {}: {e}", dir.display()));
    for d in deps {
        println!("cargo:rerun-if-changed={}", d.display());
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("msgs.rs");
    std::fs::write(&out, tokens.to_string())
        .unwrap_or_else(|e| panic!("writing {}: {e}", out.display()));
}
