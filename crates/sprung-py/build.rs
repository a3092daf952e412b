//! Lets `cargo test` binaries, which embed Python, find libpython at run time (an rpath to
//! the interpreter's library directory). The extension module maturin builds does not link
//! libpython, so this adds nothing to it.

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
}
