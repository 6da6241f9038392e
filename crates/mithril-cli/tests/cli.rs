//! The `mithril` command's tests: each runs the built binary as a user would.
//! `cargo test --release -p mithril-cli --test cli restart_signals::` runs one file's tests.

#[path = "output_folder.rs"]
mod output_folder;
#[path = "restart_signals.rs"]
mod restart_signals;
#[path = "t0_snapshot.rs"]
mod t0_snapshot;
#[path = "validate_quick.rs"]
mod validate_quick;
