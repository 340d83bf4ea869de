//! No code: this crate exists for its `Cargo.toml`, which unifies the
//! features of a few dependencies across the workspace's builds (see there).
