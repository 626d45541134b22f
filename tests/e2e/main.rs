//! End-to-end tests of the `fem` and `couple` binaries: exit codes, what they print and
//! what they write.

mod couple;
mod mesh_info;
mod modal;
mod reduce;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Run the `fem` binary with `args` from the workspace root.
pub fn fem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fem"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the fem binary runs")
}

/// Run `fem` with `args`, require success, and return its standard output.
pub fn fem_ok(args: &[&str]) -> String {
    let out = fem(args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "fem {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// A fresh empty folder under the target directory for one test's outputs.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
