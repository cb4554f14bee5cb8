//! What the ROS-recording tests share: the third-party Python packages
//! they check sweeper against.

use std::process::Command;

/// Whether `python3` imports every module of `modules` (comma-separated, as
/// in `import a, b`). Under CI they must be there (.ci/run installs them);
/// elsewhere the test prints a SKIP line naming `pip` and should return.
pub fn have_python(modules: &str, pip: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            !sweeper_testkit::in_ci(),
            "python3 with {modules} is required under CI"
        );
        eprintln!("SKIP: pip install {pip}");
    }
    ok
}
