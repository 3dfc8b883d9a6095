//! The boundedness soak (long; not part of the test run): every learning law for `--factor` ×
//! its scenario's duration in process, printed as a markdown table (`tests::soak`). Exits 1 if
//! a law with a robustifying term did not stay bounded (or a loop unstable by design did not
//! diverge), 2 on a usage or setup error.
//!
//! `cargo run --release -p tests --bin soak -- [--factor 100] [--only ex4_3_1_ideal,...]`

/// The boundedness soak of every learning law.
#[derive(clap::Parser, Debug)]
#[command(name = "soak")]
struct Cli {
    /// Run length as a multiple of each scenario's duration.
    #[arg(long, default_value_t = 100.0)]
    factor: f64,
    /// Only these scenarios (file stems, comma-separated).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
}

fn main() {
    let cli = <Cli as clap::Parser>::parse();
    if !(cli.factor.is_finite() && cli.factor >= 1.0) {
        eprintln!(
            "error: --factor must be a finite number >= 1, got {}",
            cli.factor
        );
        std::process::exit(2);
    }
    for name in &cli.only {
        if !tests::soak::LAWS.iter().any(|l| l.scenario == name) {
            eprintln!("error: --only {name}: not a law of the soak (tests/src/soak.rs LAWS)");
            std::process::exit(2);
        }
    }
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    println!(
        "soak: {}× each scenario's duration; load average at start {} ({cores} cores)\n",
        cli.factor,
        tests::latency::load_average()
    );
    println!("{}", tests::soak::TABLE_HEADER);
    let mut failed = Vec::new();
    for law in tests::soak::LAWS
        .iter()
        .filter(|l| cli.only.is_empty() || cli.only.iter().any(|n| n == l.scenario))
    {
        match tests::soak::soak(law, cli.factor) {
            Ok(r) => {
                println!("{}", tests::soak::table_row(&r));
                if !r.as_expected() {
                    failed.push(law.scenario);
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2);
            }
        }
    }
    for (name, why) in tests::soak::NOT_COVERED {
        println!("\nnot covered: {name} ({why})");
    }
    println!("\nload average at end {}", tests::latency::load_average());
    if !failed.is_empty() {
        eprintln!("not as the book requires (robustified laws bounded, unstable loops diverged): {failed:?}");
        std::process::exit(1);
    }
}
