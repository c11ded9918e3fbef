//! The `ambit` command line.
fn main() {}
