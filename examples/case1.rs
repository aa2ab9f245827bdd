//! Case 1 of the paper: `cargo run --release --example case1 [CONFIG]`.
//! Reads `configs/case1.toml` (θ2 held exactly), writes `out/case1/` and figures in `plots/`.

fn main() -> std::process::ExitCode {
    redres_example::main_for("configs/case1.toml")
}

#[path = "common/mod.rs"]
mod redres_example;
