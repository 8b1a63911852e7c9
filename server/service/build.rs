//! `sqlx::migrate!` embeds `migrations/` when this crate compiles; without this line a
//! new migration file would not rebuild the crate, and the binary would lack its table.

fn main() {
    println!("cargo:rerun-if-changed=../../migrations");
}
