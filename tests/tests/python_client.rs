//! The Python client's suite, run from `cargo test`: a virtual environment under
//! `target/python-venv` (created once, reused), the package installed editable with its `test`
//! extra (pytest, jsonschema, mcap, pandas, matplotlib) from the Python package index, then
//! pytest on `client/python/tests/` (the layout check against `cldnav schema layout --json`, a
//! round trip of every message type through a running daemon, bad input refused with the named
//! reason, `examples/robot_loop.py` reaching the goal on factory, every message of recorded
//! traces validated against its channel's schema, and `examples/trace_to_pandas.py`). Without python3 or its venv module the test fails and says what to install.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cldnav_tests::cldnav_bin;

const INSTALL_HINT: &str = "Debian: apt-get install python3 python3-venv";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the workspace root").to_path_buf()
}

fn output(cmd: &mut Command, what: &str) -> Output {
    cmd.output().unwrap_or_else(|e| panic!("cannot run {what}: {e} ({INSTALL_HINT})"))
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The virtual environment's interpreter, created (and the package installed) when missing or
/// when `pyproject.toml` changed since the last install.
fn venv_python(target: &Path) -> PathBuf {
    let venv = target.join("python-venv");
    let python = venv.join("bin").join("python");
    let pyproject = repo().join("client/python/pyproject.toml");
    let wanted = std::fs::read_to_string(&pyproject).expect("client/python/pyproject.toml");
    let stamp = venv.join(".cldnav-installed");
    if python.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == wanted) {
        return python;
    }
    let version = output(Command::new("python3").arg("--version"), "python3");
    assert!(version.status.success(), "python3 does not run ({INSTALL_HINT}):\n{}", text(&version));
    if !python.exists() {
        let made = output(Command::new("python3").args(["-m", "venv"]).arg(&venv), "python3 -m venv");
        assert!(
            made.status.success(),
            "python3 -m venv {} failed; the venv module (with ensurepip) is missing? ({INSTALL_HINT}):\n{}",
            venv.display(),
            text(&made)
        );
    }
    let installed = output(
        Command::new(&python)
            .args(["-m", "pip", "install", "--disable-pip-version-check", "--quiet", "--editable"])
            .arg(format!("{}[test]", repo().join("client/python").display())),
        "pip",
    );
    assert!(
        installed.status.success(),
        "pip could not install client/python[test] from the Python package index:\n{}",
        text(&installed)
    );
    std::fs::write(&stamp, wanted).expect("write the install stamp");
    python
}

#[test]
fn python_client_suite_passes() {
    let bin = cldnav_bin();
    let target = bin.parent().and_then(Path::parent).expect("target/<profile>/cldnav").to_path_buf();
    let python = venv_python(&target);
    let run = output(
        Command::new(&python)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"])
            .current_dir(repo().join("client/python"))
            .env("CLDNAV_BIN", &bin)
            .env("PYTHONDONTWRITEBYTECODE", "1"),
        "pytest",
    );
    let printed = text(&run);
    // pytest exits 5 when it collected nothing: that is a failure here, as any other non-zero.
    assert!(run.status.success(), "the Python suite failed (exit {:?}):\n{printed}", run.status.code());
    let last = printed.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
    assert!(last.contains(" passed") && !last.contains("failed"), "unexpected pytest summary: {last}");
    println!("pytest: {last}");
}
