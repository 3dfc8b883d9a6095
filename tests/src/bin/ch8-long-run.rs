//! Chapter 8's long runs (not part of the test run): Tables 8.3.1–8.4.2 for `--steps` steps in
//! process under each u_r reading, with and without the ĝ ceiling, printed as the markdown
//! table of docs/book/ch8.md (`tests::ch8_long_run`). Exits 2 on a usage or setup error.
//!
//! `cargo run --release -p tests --bin ch8-long-run -- [--steps 1000000] [--g-high 3 ...] [--inner-rate 1e-6] [--only ex8_3_1_one_layer_pe,...]`

use shared_types::config::RobustControlKind;
use tests::ch8_long_run::{long_run, table_row, Variant, TABLES, TABLE_HEADER};

/// Chapter 8's long runs.
#[derive(clap::Parser, Debug)]
#[command(name = "ch8-long-run")]
struct Cli {
    /// Steps of every run.
    #[arg(long, default_value_t = 1_000_000)]
    steps: u64,
    /// The ceilings g_high to try besides none (repeatable).
    #[arg(long = "g-high", default_values_t = [3.0])]
    g_high: Vec<f64>,
    /// Also run the multilayer tables with both nets' inner layers at this fixed rate.
    #[arg(long)]
    inner_rate: Option<f64>,
    /// Only these tables (scenario file stems, comma-separated).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
}

fn main() {
    let cli = <Cli as clap::Parser>::parse();
    if cli.steps < 8 {
        eprintln!("error: --steps must be at least 8, got {}", cli.steps);
        std::process::exit(2);
    }
    println!(
        "chapter 8 long runs: {} steps each; load average at start {}\n",
        cli.steps,
        tests::latency::load_average()
    );
    println!("{TABLE_HEADER}");
    let mut ceilings = vec![None];
    ceilings.extend(cli.g_high.iter().map(|h| Some(*h)));
    for table in TABLES
        .iter()
        .filter(|t| cli.only.is_empty() || cli.only.iter().any(|n| n == *t))
    {
        let mut inner = vec![None];
        if table.contains("multilayer") && cli.inner_rate.is_some() {
            inner.push(cli.inner_rate);
        }
        for (inner_rate, g_high, robust) in inner.iter().flat_map(|i| {
            ceilings.iter().flat_map(move |g| {
                [RobustControlKind::CeGLow, RobustControlKind::CeFloored].map(|r| (*i, *g, r))
            })
        }) {
            {
                let started = std::time::Instant::now();
                let variant = Variant {
                    robust,
                    g_high,
                    inner_rate,
                };
                match long_run(table, variant, cli.steps) {
                    Ok(r) => println!(
                        "{} <!-- {:.1} s -->",
                        table_row(&r),
                        started.elapsed().as_secs_f64()
                    ),
                    Err(e) => {
                        eprintln!("error: {e}");
                        std::process::exit(2);
                    }
                }
            }
        }
    }
    println!("\nload average at end {}", tests::latency::load_average());
}
