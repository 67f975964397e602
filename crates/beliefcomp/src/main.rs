//! The `beliefcomp` command line.

fn main() {}
