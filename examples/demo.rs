//! The main demo (being written).
fn main() {
    println!("diffdrive demo: being written");
}
