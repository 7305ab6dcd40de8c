//! The `delmesh` command.
fn main() {}
