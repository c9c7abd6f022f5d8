//! flexarm CLI
fn main() {}
