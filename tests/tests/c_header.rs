//! The C header against the Rust layout: `schema/include/cldnav.h` is what `cldnav schema
//! header` prints now, and a C program compiled with `cc` (and the header compiled as C++ with
//! `c++`) reports for every type and field the size, alignment and offset that `cldnav schema
//! layout --json` states.

use std::path::{Path, PathBuf};
use std::process::Command;

use cldnav_tests::run;
use serde_json::Value;

fn header_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../schema/include/cldnav.h")
}

fn layout() -> Value {
    let out = run(&["schema", "layout", "--json"]);
    assert!(out.status.success(), "cldnav schema layout failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("layout JSON")
}

/// A compiler by name, or a failure that says what to install.
fn compiler(name: &str, package: &str) -> String {
    let found = Command::new(name).arg("--version").output().is_ok_and(|o| o.status.success());
    assert!(found, "`{name}` is missing: the header test needs a {name} compiler (Debian: apt-get install {package})");
    name.to_string()
}

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cldnav-c-header-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn committed_header_is_the_generated_one() {
    let out = run(&["schema", "header"]);
    assert!(out.status.success(), "cldnav schema header failed: {}", String::from_utf8_lossy(&out.stderr));
    let generated = String::from_utf8(out.stdout).expect("UTF-8 header");
    let committed = std::fs::read_to_string(header_path()).expect("schema/include/cldnav.h exists");
    assert!(
        generated == committed,
        "schema/include/cldnav.h is out of date: regenerate it with\n  cargo run -- schema header > schema/include/cldnav.h"
    );
}

#[test]
fn c_compiler_agrees_with_the_layout() {
    let cc = compiler("cc", "gcc");
    let layout = layout();
    let mut program = String::from("#include <stdio.h>\n#include \"cldnav.h\"\nint main(void) {\n");
    let mut expected = Vec::new();
    for t in layout["types"].as_array().expect("types") {
        let c = t["c_name"].as_str().expect("c_name");
        let name = t["name"].as_str().expect("name");
        program.push_str(&format!("    printf(\"{name} %zu %zu\\n\", sizeof({c}), (size_t)_Alignof({c}));\n"));
        expected.push(format!("{name} {} {}", t["size"], t["align"]));
        for f in t["fields"].as_array().expect("fields") {
            let field = f["name"].as_str().expect("field name");
            program.push_str(&format!(
                "    printf(\"{name}.{field} %zu %zu\\n\", offsetof({c}, {field}), sizeof((({c} *)0)->{field}));\n"
            ));
            expected.push(format!("{name}.{field} {} {}", f["offset"], f["size"]));
        }
    }
    for (group, prefix) in [
        ("status_codes", "CLDNAV_STATUS"),
        ("progress_codes", "CLDNAV_PROGRESS"),
        ("control_kinds", "CLDNAV_CONTROL"),
        ("scheme_codes", "CLDNAV_SCHEME"),
    ] {
        for code in layout[group].as_array().expect("codes") {
            let rust = code["name"].as_str().expect("code name");
            let c = format!("{prefix}_{}", cldnav_client::schema::layout::upper_snake(rust));
            program.push_str(&format!("    printf(\"{group}.{rust} %d\\n\", (int){c});\n"));
            expected.push(format!("{group}.{rust} {}", code["value"]));
        }
    }
    program.push_str("    return 0;\n}\n");

    let dir = scratch("c");
    std::fs::write(dir.join("layout.c"), &program).expect("write layout.c");
    let include = header_path().parent().expect("include dir").to_path_buf();
    let bin = dir.join("layout");
    let out = Command::new(&cc)
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(&include)
        .arg(dir.join("layout.c"))
        .arg("-o")
        .arg(&bin)
        .output()
        .expect("cc runs");
    assert!(out.status.success(), "cc could not compile the header:\n{}", String::from_utf8_lossy(&out.stderr));
    let printed = Command::new(&bin).output().expect("the layout program runs");
    assert!(printed.status.success());
    let printed = String::from_utf8(printed.stdout).expect("UTF-8");
    let lines: Vec<&str> = printed.lines().collect();
    assert_eq!(lines.len(), expected.len());
    for (got, want) in lines.iter().zip(&expected) {
        assert_eq!(got, want, "C and Rust disagree");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn header_compiles_as_cpp() {
    let cxx = compiler("c++", "g++");
    let dir = scratch("cpp");
    let source = dir.join("layout.cpp");
    std::fs::write(
        &source,
        "#include \"cldnav.h\"\nint main() { cldnav_PlanSample p{}; return p.status == CLDNAV_STATUS_OK ? 0 : 1; }\n",
    )
    .expect("write layout.cpp");
    let include = header_path().parent().expect("include dir").to_path_buf();
    let out = Command::new(&cxx)
        .args(["-std=c++17", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(&include)
        .arg(&source)
        .arg("-o")
        .arg(dir.join("layout"))
        .output()
        .expect("c++ runs");
    assert!(out.status.success(), "c++ could not compile the header:\n{}", String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}
