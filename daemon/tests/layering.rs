//! The house rule, checked: no module of the daemon library imports from a floor above its own.
//!
//! Floors, bottom up: `stats` and `model` (pure math) < `problem` (the conic program) <
//! `planner` < `scenario` < the wings (`service`, `trace`, `sim`, `fit`, `bench`) < the binary.
//! Among the wings: the trace never imports the service (the service hands it a record), the
//! service never imports the simulator, the bench or the fitting tools, and the simulator never
//! imports the service. Every `crate::<module>` path in a module's source files counts, in
//! `use` lines and inline paths alike, up to the file's `#[cfg(test)]` module: unit tests may
//! take their fixtures from a higher floor (a built-in scene), the library may not.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The modules each module may name with `crate::`.
fn allowed(module: &str) -> Option<&'static [&'static str]> {
    const LOW: &[&str] = &["stats", "model"];
    Some(match module {
        "stats" => &[],
        "model" => &["model"],
        "problem" => &["model", "problem"],
        "planner" => &["stats", "model", "problem", "planner"],
        "scenario" => &["stats", "model", "problem", "planner", "scenario"],
        "trace" => &["stats", "model", "problem", "planner", "scenario", "trace"],
        "service" => &["stats", "model", "problem", "planner", "scenario", "trace", "service"],
        "fit" => &["stats", "model", "problem", "planner", "scenario", "fit"],
        "sim" => &["stats", "model", "problem", "planner", "scenario", "trace", "sim"],
        "bench" => &["stats", "model", "problem", "planner", "scenario", "trace", "sim", "service", "bench"],
        _ if LOW.contains(&module) => LOW,
        _ => return None,
    })
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The module named first by every `crate::` path in `text`; a group `crate::{a::x, b}`
/// counts each of its items.
fn crate_paths(text: &str) -> BTreeSet<String> {
    let ident = |s: &str| s.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>();
    let mut found = BTreeSet::new();
    for (i, _) in text.match_indices("crate::") {
        if text[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == '$') {
            continue; // another crate's name ending in `crate`, or a macro's `$crate`
        }
        let rest = &text[i + "crate::".len()..];
        let Some(group) = rest.strip_prefix('{') else {
            found.insert(ident(rest));
            continue;
        };
        // The group's items at brace depth 0, each up to its top-level comma.
        let (mut depth, mut item) = (0usize, String::new());
        for c in group.chars() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => break,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    found.insert(ident(&std::mem::take(&mut item)));
                }
                _ if depth == 0 => item.push(c),
                _ => {}
            }
        }
        found.insert(ident(&item));
    }
    found.retain(|m| !m.is_empty());
    found
}

#[test]
fn no_module_imports_from_a_higher_floor() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut violations = Vec::new();
    for entry in std::fs::read_dir(&src).expect("daemon/src") {
        let path = entry.expect("entry").path();
        let Some(module) = path.file_stem().and_then(|s| s.to_str()).map(str::to_string) else { continue };
        if module == "lib" || module == "bin" {
            continue;
        }
        let allowed = allowed(&module).unwrap_or_else(|| panic!("module `{module}` has no floor: add it to allowed()"));
        let mut files = Vec::new();
        if path.is_dir() {
            rust_files(&path, &mut files);
        } else {
            files.push(path.clone());
        }
        for file in files {
            let text = std::fs::read_to_string(&file).expect("source file");
            let library = text.split("#[cfg(test)]").next().unwrap_or("");
            for used in crate_paths(library) {
                if !allowed.contains(&used.as_str()) {
                    violations.push(format!("{}: `{module}` imports `crate::{used}`", file.display()));
                }
            }
        }
    }
    assert!(violations.is_empty(), "imports against the floors:\n{}", violations.join("\n"));
}

/// The one door between wire and domain: `model/` and `planner/` name the schema crate only for
/// the wire's acceptance checks, which the schema crate and the daemon must apply identically (a
/// client that pre-checks with the schema crate must not be told "fine" and then refused): the
/// polygon check (`model/geometry`) and the motion limits and check (`model/motion.rs`). The
/// planner names no schema path at all; its copies of the wire's capacities are tested against
/// the schema's in `service/wire.rs`. Every other conversion between schema and domain types
/// lives in `service/wire.rs`.
const SCHEMA_EXCEPTIONS: &[(&str, &str)] = &[
    ("model/geometry", "validate::check_convex"),
    ("model/geometry", "validate::PolygonIssue"),
    ("model/geometry", "validate::{check_convex, PolygonIssue}"),
    ("model/motion.rs", "motion::"),
];

/// Every `cldnav_schema::` path in `text`, from the name after it to the end of the path.
fn schema_paths(text: &str) -> Vec<String> {
    text.match_indices("cldnav_schema::")
        .map(|(i, m)| {
            let rest = &text[i + m.len()..];
            let end = rest.find([';', '(', ')', '`', '\n']).unwrap_or(rest.len());
            rest[..end].trim().to_string()
        })
        .collect()
}

#[test]
fn model_and_planner_meet_the_wire_only_through_the_named_exception() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut violations = Vec::new();
    for floor in ["model", "planner"] {
        let mut files = Vec::new();
        rust_files(&src.join(floor), &mut files);
        for file in files {
            let rel = file.strip_prefix(&src).expect("under src").to_string_lossy().replace('\\', "/");
            let text = std::fs::read_to_string(&file).expect("source file");
            let library = text.split("#[cfg(test)]").next().unwrap_or("");
            let code: String =
                library.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n");
            for path in schema_paths(&code) {
                let allowed = SCHEMA_EXCEPTIONS.iter().any(|(f, p)| rel.starts_with(f) && path.starts_with(p));
                if !allowed {
                    violations.push(format!("{rel}: cldnav_schema::{path}"));
                }
            }
        }
    }
    assert!(violations.is_empty(), "schema imports outside the named exception:\n{}", violations.join("\n"));
}

#[test]
fn the_schema_checker_sees_a_new_import() {
    let found = schema_paths("use cldnav_schema::ProgressCode;\nlet x = cldnav_schema::MotionWire { vx: 0.0 };");
    assert_eq!(found, ["ProgressCode", "MotionWire { vx: 0.0 }"]);
    assert!(!SCHEMA_EXCEPTIONS.iter().any(|(f, p)| "planner/progress.rs".starts_with(f) && found[0].starts_with(p)));
}

#[test]
fn the_checker_sees_grouped_and_inline_paths() {
    let found = crate_paths("use crate::{model::geometry::Vec2, planner::{Plan, mm}};\nlet x = crate::sim::f();");
    assert_eq!(found.into_iter().collect::<Vec<_>>(), ["model", "planner", "sim"]);
}
