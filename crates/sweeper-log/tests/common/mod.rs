//! What the ROS-recording tests share: the third-party Python packages
//! they check sweeper against, and the specification-based MCAP doctor.
#![allow(dead_code)] // each test binary uses a part

use std::path::Path;
use std::process::Command;

/// Whether `python3` imports every module of `modules` (comma-separated, as
/// in `import a, b`), by `sweeper_testkit::python_modules`: under CI they
/// must be there (.ci/run installs them); elsewhere the test prints a SKIP
/// line naming `pip` and should return.
pub fn have_python(modules: &str, pip: &str) -> bool {
    let list: Vec<&str> = modules.split(',').map(str::trim).collect();
    sweeper_testkit::python_modules(&list, pip)
}

/// `tests/support/doctor_mcap.py` on `mcap` (the MCAP specification's
/// structural checks, Python standard library only): `Ok(its ok: line)` or
/// `Err(every problem it printed)`.
pub fn doctor_mcap(mcap: &Path) -> Result<String, String> {
    let o = Command::new("python3")
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../sweeper-log/tests/support/doctor_mcap.py"),
        )
        .arg(mcap)
        .output()
        .expect("python3 runs");
    let said =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    if o.status.success() {
        Ok(said)
    } else {
        Err(said)
    }
}
