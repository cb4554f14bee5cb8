//! Third-party Python packages that some tests check sweeper's output with
//! (`rosbags`, `mcap`, `mcap-ros2-support`; `.ci/run` pip-installs them).
//!
//! Same rule as [`crate::shared_data`]: outside CI a missing package prints
//! `SKIP: ...` and the test returns; under CI it fails the test, so a green
//! CI run means the third-party checks ran.

use std::process::Command;

/// True when `python3` can import every module in `modules` (import names,
/// e.g. `"mcap_ros2"`). When it cannot: under CI this panics naming the
/// modules; otherwise it prints `SKIP: ... (pip install <pip>)` and returns
/// false, and the test should return.
pub fn python_modules(modules: &[&str], pip: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {}", modules.join(", "))])
        .output()
        .is_ok_and(|o| o.status.success());
    decide(ok, modules, pip, crate::in_ci())
}

fn decide(ok: bool, modules: &[&str], pip: &str, ci: bool) -> bool {
    if ok {
        return true;
    }
    if ci {
        panic!(
            "python3 cannot import {} under CI (CI must run the third-party checks: pip install {pip})",
            modules.join(", ")
        );
    }
    eprintln!(
        "SKIP: python3 cannot import {} (pip install {pip})",
        modules.join(", ")
    );
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn importable_modules_run_in_and_outside_ci() {
        assert!(decide(true, &["m"], "m", false));
        assert!(decide(true, &["m"], "m", true));
    }

    #[test]
    fn a_missing_module_skips_outside_ci() {
        assert!(!decide(false, &["no_such_module"], "x", false));
    }

    #[test]
    #[should_panic(expected = "no_such_module")]
    fn a_missing_module_fails_under_ci_naming_it() {
        decide(false, &["no_such_module"], "x", true);
    }

    #[test]
    fn a_module_python_cannot_import_is_reported_missing() {
        // Outside CI only (under CI the panic is the point of the helper).
        if !crate::in_ci() {
            assert!(!python_modules(&["sweeper_no_such_module_xyz"], "x"));
        }
    }
}
