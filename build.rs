//! Adds the rpaths of the Z3 library (docs/DESIGN.md §8): `$ORIGIN/../lib` first, where
//! `make install` puts `libz3` beside the installed binary (`PREFIX/bin`, `PREFIX/lib`),
//! so that an installed copy runs wherever the checkout is or goes; then the pinned
//! library in the checkout's `.deps/z3/lib`, so that the binary and the tests in
//! `target/` find it without `LD_LIBRARY_PATH`. The linker receives `$ORIGIN` verbatim
//! (cargo passes link arguments without a shell); the dynamic loader expands it.
fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo:rustc-link-arg=-Wl,-rpath,$ORIGIN/../lib");
    println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}/.deps/z3/lib");
    println!("cargo:rerun-if-changed=build.rs");
}
