//! What the command-line tests share: running the built binary.

use std::process::Command;

/// Runs `sacm ARGS` (with `CI` set: no progress bars) and returns its exit status, stdout and
/// stderr.
pub fn sacm(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sacm"))
        .args(args)
        .env("CI", "1")
        .output()
        .expect("sacm runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}
