//! `cargo xtask reproduce toy|wean|longwood|people`.

fn main() {}
