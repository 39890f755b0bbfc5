//! Adds an rpath to the pinned Z3 library (docs/DESIGN.md §8) so that the binary and the tests
//! find `libz3.so` without `LD_LIBRARY_PATH`.
fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}/.deps/z3/lib");
    println!("cargo:rerun-if-changed=build.rs");
}
