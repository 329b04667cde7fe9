//! The `pointweave` command-line tool.
fn main() {}
