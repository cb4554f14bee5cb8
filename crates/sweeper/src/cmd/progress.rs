//! The one progress bar of the CLI: shown on a terminal, absent when
//! stderr is piped or redirected (so logs and tests stay clean).

use std::io::IsTerminal;

/// A bar of `len` steps labelled `msg`, or `None` when stderr is not a
/// terminal. `unit` names the steps ("scans", "runs"; "" for none).
pub fn bar(len: u64, msg: &str, unit: &str) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(len);
        let template =
            format!("{{msg:>10}} [{{bar:40}}] {{pos}}/{{len}} {unit} {{per_sec}} eta {{eta}}");
        b.set_style(
            indicatif::ProgressStyle::with_template(&template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message(msg.to_string());
        b
    })
}
