//! Locating the read-only data folder that sits beside the repository
//! (`../shared` from the repository root, see shared/README.md).
//!
//! Outside CI a test whose data is absent prints `SKIP: <path> missing` and
//! passes, so a contributor without the data can still run the suite. Under
//! CI (the `CI` environment variable set, as `.ci/run` is run) the same
//! absence is a failure: a green CI run must mean the data-backed tests ran.

use std::path::{Path, PathBuf};

/// True when the `CI` environment variable is set to anything but empty,
/// `0` or `false`.
pub fn in_ci() -> bool {
    match std::env::var("CI") {
        Ok(v) => {
            let v = v.trim();
            !(v.is_empty() || v == "0" || v.eq_ignore_ascii_case("false"))
        }
        Err(std::env::VarError::NotUnicode(_)) => true,
        Err(std::env::VarError::NotPresent) => false,
    }
}

/// `../shared/data`, seen from the repository root (whether or not it exists).
pub fn shared_root() -> PathBuf {
    // This crate is crates/sweeper-testkit: up two levels is the repository
    // root, up three is the folder that holds `shared/` beside it.
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

/// The path of `rel` (e.g. `"slam/intel910_odom.clf"` or `"maps/ipa"`) under
/// `../shared/data`, if it exists.
///
/// When it does not: under CI this panics naming the path (the test fails);
/// otherwise it prints `SKIP: <path> missing` and returns `None`, and the test
/// should return.
///
/// ```no_run
/// let Some(log) = sweeper_testkit::shared_data("slam/intel910_odom.clf") else {
///     return;
/// };
/// assert!(log.is_file());
/// ```
pub fn shared_data(rel: &str) -> Option<PathBuf> {
    let p = shared_root().join(rel);
    resolve(p, in_ci())
}

fn resolve(p: PathBuf, ci: bool) -> Option<PathBuf> {
    if p.exists() {
        return Some(p);
    }
    if ci {
        panic!(
            "shared test data missing under CI: {} (CI must run every data-backed test)",
            p.display()
        );
    }
    eprintln!("SKIP: {} missing", p.display());
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_existing_path_is_returned_in_and_outside_ci() {
        let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(resolve(here.clone(), false), Some(here.clone()));
        assert_eq!(resolve(here.clone(), true), Some(here));
    }

    #[test]
    fn a_missing_path_is_none_outside_ci() {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("no-such-file.xyz");
        assert_eq!(resolve(p, false), None);
    }

    #[test]
    #[should_panic(expected = "no-such-file.xyz")]
    fn a_missing_path_fails_under_ci_naming_the_path() {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("no-such-file.xyz");
        let _ = resolve(p, true);
    }
}
