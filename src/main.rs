fn main() {
    println!("flexcurve");
}
