//! The `mithril` command's tests: each runs the built binary as a user would.
//! `cargo test --release -p mithril-cli --test cli restart_signals::` runs one file's tests.

#[path = "output_folder.rs"]
mod output_folder;
#[path = "plot.rs"]
mod plot;
#[path = "python_module.rs"]
mod python_module;
#[path = "restart_signals.rs"]
mod restart_signals;
#[path = "t0_snapshot.rs"]
mod t0_snapshot;
#[path = "validate_quick.rs"]
mod validate_quick;

/// Width and height from a PNG's signature and IHDR chunk, or None if it is not a PNG.
pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    if bytes.len() < 33 || bytes[..8] != SIGNATURE || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
    Some((be(16), be(20)))
}
