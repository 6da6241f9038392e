//! Records how the binary was built, for the `Code` group of its snapshots: the git commit of
//! the working tree (with "+modified" when it has uncommitted changes to tracked files), the
//! compiler, the profile and the target features.

use std::path::Path;
use std::process::Command;

fn run(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Rebuild when the commit changes (HEAD moves, or the branch it names gets a commit).
    let git_dir = root.join(".git");
    println!("cargo:rerun-if-changed={}", git_dir.join("HEAD").display());
    if let Ok(head) = std::fs::read_to_string(git_dir.join("HEAD"))
        && let Some(reference) = head.trim().strip_prefix("ref: ")
    {
        println!(
            "cargo:rerun-if-changed={}",
            git_dir.join(reference).display()
        );
    }
    println!("cargo:rerun-if-changed=build.rs");
    let dir = root.display().to_string();
    let hash = run("git", &["-C", &dir, "rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let modified = run(
        "git",
        &["-C", &dir, "status", "--porcelain", "--untracked-files=no"],
    )
    .is_some_and(|s| !s.is_empty());
    let hash = if modified {
        format!("{hash}+modified")
    } else {
        hash
    };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let compiler = run(&rustc, &["-V"]).unwrap_or_else(|| "unknown".into());
    let profile = std::env::var("PROFILE").unwrap_or_default();
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    println!("cargo:rustc-env=MITHRIL_GIT_HASH={hash}");
    println!("cargo:rustc-env=MITHRIL_COMPILER={compiler}");
    println!("cargo:rustc-env=MITHRIL_PROFILE={profile}");
    println!("cargo:rustc-env=MITHRIL_TARGET_FEATURES={features}");
}
