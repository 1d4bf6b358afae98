//! `tactus demo`: every paper's experiments on a reduced budget, end to end.
use std::path::PathBuf;

use anyhow::Result;
use clap::Args as ClapArgs;
use tactus_experiments::demo::{Budget, DemoContext};
use tactus_report::{Report, Run};
use tactus_sim::Catalog;

use crate::progress::Bars;

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Where the demo writes its datasets, plots and report (reruns reuse the datasets).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Seed of every collection and experiment.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run the papers' full sizes instead of the reduced budget (takes much longer).
    #[arg(long)]
    pub full: bool,
}

pub fn run(args: Args) -> Result<()> {
    let started = std::time::Instant::now();
    let catalog = Catalog::default_catalog()?;
    let bars = Bars::default();
    let note = |s: &str| eprintln!("note: {s}");
    let ctx = DemoContext {
        out: args.out.clone(),
        seed: args.seed,
        catalog: &catalog,
        progress: &bars,
        budget: if args.full {
            Budget::Full
        } else {
            Budget::Reduced
        },
        note: &note,
    };
    let mut report = Report::new("Tactus demo: the papers' experiments, reduced")
        .with_run(Run::this_process(args.seed));
    let out = args.out.as_path();
    tactus_report::world::section(&mut report, &tactus_experiments::world::demo(&ctx)?, out)?;
    print_last(&report);
    let control = tactus_experiments::control::demo(&ctx)?;
    let pictures = tactus_experiments::control::demo_pictures(&ctx, &control)?;
    tactus_report::control::section(&mut report, &control, &pictures, out)?;
    print_last(&report);
    let stability = tactus_experiments::stability::demo(&ctx)?;
    tactus_report::stability::section(&mut report, &stability, out)?;
    print_last(&report);
    let reflex = tactus_experiments::reflex::demo(&ctx)?;
    let pictures = tactus_experiments::reflex::demo_pictures(&ctx, &reflex)?;
    tactus_report::reflex::section(&mut report, &reflex.result, &pictures, out)?;
    print_last(&report);
    let correction = tactus_experiments::correction::demo(&ctx)?;
    let pictures = tactus_experiments::correction::demo_pictures(&ctx, &correction)?;
    tactus_report::correction::section(&mut report, &correction, &pictures, out)?;
    print_last(&report);
    let (lfd, pictures) = tactus_experiments::lfd::demo(&ctx)?;
    tactus_report::lfd::section(&mut report, &lfd, &pictures, out)?;
    print_last(&report);
    let path = report.write(&args.out)?;
    println!(
        "report: {} ({:.0} s)",
        path.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Prints the tables of the section just added.
fn print_last(report: &Report) {
    for t in report
        .sections()
        .iter()
        .last()
        .into_iter()
        .flat_map(|s| s.tables())
    {
        println!("{}", t.to_terminal());
    }
}
