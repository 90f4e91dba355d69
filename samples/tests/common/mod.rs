//! What the command-line tests share: running a program that must succeed, reading the JSON
//! it wrote.
#![allow(dead_code)] // each test binary uses a part of it
use std::path::Path;
use std::process::{Command, Output};

/// Run `cmd`, failing the test with its stderr (and `what`) unless it exits 0.
#[track_caller]
pub fn run_ok(what: &str, cmd: &mut Command) -> Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The JSON file `path`.
#[track_caller]
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
