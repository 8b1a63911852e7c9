//! `feedtrack`: the operator console and real-time controller.

fn main() {
    println!(
        "feedtrack {} — the console service is not built yet; `cargo test --workspace` runs the control core's tests",
        env!("CARGO_PKG_VERSION")
    );
}
