//! `--profile`: the libraries' developer timings (`tracing` events at
//! debug level, e.g. target `sweeper_cover::profile`) printed on stderr,
//! one line each. Without the flag no subscriber is installed and the
//! events cost nothing.

/// Prints every debug-level event on stderr from now on.
pub fn to_stderr() {
    // A second call (or another subscriber) leaves the first in place.
    let _ = tracing_subscriber::fmt()
        .with_max_level(tracing_subscriber::filter::LevelFilter::DEBUG)
        .with_writer(std::io::stderr)
        .without_time()
        .with_target(false)
        .with_level(false)
        .try_init();
}
