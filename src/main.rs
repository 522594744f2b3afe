//! The `ballast` command line.

fn main() {
    println!("ballast");
}
