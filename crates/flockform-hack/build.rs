//! Empty: cargo compiles (and so unifies the features of) build
//! dependencies only for a package with a build script.
fn main() {}
