//! Writes the ten logs of the independent screw-cable bench sweep (the null case and each
//! hidden effect) as CSV files the `sinew` CLI reads:
//! `cargo run -p sinew-testing --example screw_bench_logs -- DIR [SECONDS] [SEED]`.

use sinew_testing::screw_bench::{simulate, BenchCase, HiddenEffect};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "independent_logs".into()));
    let duration: f64 = args
        .next()
        .map_or(30.0, |s| s.parse().expect("SECONDS: a number"));
    let seed: u64 = args
        .next()
        .map_or(1, |s| s.parse().expect("SEED: an integer"));
    std::fs::create_dir_all(&dir).expect("the output folder can be created");
    for (i, effect) in HiddenEffect::sweep().into_iter().enumerate() {
        let case = BenchCase {
            duration,
            ..BenchCase::new(effect, seed + i as u64)
        };
        let path = dir.join(format!("{}.csv", effect.name()));
        std::fs::write(&path, simulate(&case).to_csv()).expect("the log can be written");
        println!("{}", path.display());
    }
}
