//! Captures the git commit this build comes from (and whether the work tree had changes) for
//! the reports' provenance (`armloop_rt::Provenance`). Outside a git checkout, or without git,
//! the commit is `unknown` and the build goes on.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// `git diff --quiet HEAD` exits 1 when tracked files differ from HEAD. Unlike `git status`,
/// it never writes the index: a build script that rewrote `.git/index` would change what it
/// watches and make every later cargo invocation (each integration test process runs one)
/// rebuild the whole workspace.
fn tracked_changes() -> bool {
    Command::new("git")
        .args(["diff", "--quiet", "HEAD", "--"])
        .status()
        .is_ok_and(|s| s.code() == Some(1))
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".to_string());
    // Untracked files do not make a build dirty. The flag is as of the last time HEAD moved
    // (or build.rs changed): editing a file does not rerun this script, so that an edit does
    // not rebuild everything below `rt`.
    let dirty = commit != "unknown" && tracked_changes();
    println!("cargo:rustc-env=ARMLOOP_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=ARMLOOP_GIT_DIRTY={}", u8::from(dirty));
    // Build again when HEAD moves (a commit, a checkout); not on index changes.
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        if let (Some(common), Some(head)) = (
            git(&["rev-parse", "--path-format=absolute", "--git-common-dir"]),
            git(&["symbolic-ref", "-q", "HEAD"]),
        ) {
            // Only files that exist: cargo takes a missing watched file as always changed (a
            // fresh clone may keep the branch in packed-refs only, or have no packed-refs).
            for file in [format!("{common}/{head}"), format!("{common}/packed-refs")] {
                if std::path::Path::new(&file).exists() {
                    println!("cargo:rerun-if-changed={file}");
                }
            }
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
