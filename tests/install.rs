//! Installing like a tool (issue 22 item 7): the binary's rpath has `$ORIGIN/../lib`
//! (build.rs), and `make install-files PREFIX=DIR` (what `make install` runs after the
//! build) lays out `DIR/bin/stackstl` and the Z3 library in `DIR/lib`, where the
//! installed copy loads it from — checked with the dynamic loader's own trace
//! (`LD_DEBUG=libs`), since the build tree's absolute rpath would also resolve here —
//! and runs from any folder without `LD_LIBRARY_PATH`.

mod common;

use std::path::Path;
use std::process::Command;

use common::{code, ctx, stdout, tmp};

const BIN: &str = env!("CARGO_BIN_EXE_stackstl");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_binary_looks_for_its_library_beside_itself_first() {
    let o = Command::new("readelf")
        .args(["-d", BIN])
        .output()
        .expect("readelf (binutils) runs");
    let dynamic = stdout(&o);
    let runpath = dynamic
        .lines()
        .find(|l| l.contains("(RUNPATH)") || l.contains("(RPATH)"))
        .unwrap_or_else(|| panic!("no RUNPATH in {BIN}:\n{dynamic}"));
    let first = runpath
        .split('[')
        .nth(1)
        .and_then(|r| r.split([':', ']']).next())
        .unwrap_or("");
    assert_eq!(
        first, "$ORIGIN/../lib",
        "the installed layout's library comes first: {runpath}"
    );
}

#[test]
fn make_install_layout_runs_from_any_folder() {
    let prefix = tmp();
    let o = Command::new("make")
        .args(["-s", "install-files"])
        .arg(format!("PREFIX={}", prefix.path().display()))
        .arg(format!("STACKSTL_BIN={BIN}"))
        .current_dir(root())
        .output()
        .expect("make runs");
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let installed = prefix.path().join("bin/stackstl");
    assert!(installed.is_file(), "{}", ctx(&o));
    let libs: Vec<String> = std::fs::read_dir(prefix.path().join("lib"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        libs.iter().any(|l| l.starts_with("libz3.so")),
        "the Z3 library is installed beside the binary: {libs:?}"
    );

    // from another folder, no LD_LIBRARY_PATH, a problem copied there: the library is
    // loaded from PREFIX/lib, and a synthesis and its verification work
    let work = tmp();
    std::fs::copy(
        root().join("problems/small/cooperative_1d.toml"),
        work.path().join("p.toml"),
    )
    .unwrap();
    let run = |args: &[&str]| {
        Command::new(&installed)
            .args(args)
            .current_dir(work.path())
            .env_remove("LD_LIBRARY_PATH")
            .env("LD_DEBUG", "libs")
            .output()
            .expect("the installed stackstl runs")
    };
    let o = run(&["synth", "p.toml", "-q", "-o", "c.json"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let lib_dir = std::fs::canonicalize(prefix.path().join("lib")).unwrap();
    // `calling init: PREFIX/bin/../lib/libz3.so.5.4` ($ORIGIN expanded, not normalized)
    let loaded: Vec<std::path::PathBuf> = std::str::from_utf8(&o.stderr)
        .unwrap()
        .lines()
        .filter_map(|l| l.split("calling init: ").nth(1))
        .filter(|p| p.contains("libz3"))
        .map(|p| std::fs::canonicalize(p.trim()).unwrap())
        .collect();
    assert!(
        !loaded.is_empty() && loaded.iter().all(|p| p.starts_with(&lib_dir)),
        "libz3 loaded from {}: {loaded:?}",
        lib_dir.display()
    );
    let o = run(&["verify", "c.json"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stdout(&o).contains("ACCEPTED"), "{}", ctx(&o));
}
