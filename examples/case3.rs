//! Case 3 of the paper: `cargo run --release --example case3 [CONFIG]`.
//! Reads `configs/case3.toml`, resolves φ, writes `out/case3/` and the figures in `plots/`.

fn main() -> std::process::ExitCode {
    redres_example::main_for("configs/case3.toml")
}

#[path = "common/mod.rs"]
mod redres_example;
