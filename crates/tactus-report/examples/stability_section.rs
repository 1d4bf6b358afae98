//! Paper 001's demo section alone, on datasets `tactus demo` already collected into a directory:
//! runs its experiments (reduced budget, seed 1, as the demo does), writes the section's report,
//! JSON and figures into a second directory (default: `stability_section` inside the first, so
//! the demo's own report is left alone), prints its tables and the time the experiments took.
//!
//! ```text
//! cargo run --release -p tactus-report --example stability_section -- out/demo [out/paper001]
//! ```
//!
//! For timing the section, and reading its figures, without rerunning the other papers.
use std::path::PathBuf;
use std::time::Instant;

use tactus_experiments::demo::{Budget, DemoContext};
use tactus_experiments::progress::Silent;
use tactus_report::{Report, Run};
use tactus_sim::Catalog;

fn main() {
    let mut args = std::env::args_os().skip(1).map(PathBuf::from);
    let Some(dir) = args.next() else {
        eprintln!(
            "usage: stability_section <directory holding the demo's grasp datasets> [<output \
             directory>]"
        );
        std::process::exit(2);
    };
    let out = args.next().unwrap_or_else(|| dir.join("stability_section"));
    if let Err(e) = run(dir, out) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run(dir: PathBuf, out: PathBuf) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(&out)?;
    let catalog = Catalog::default_catalog()?;
    let ctx = DemoContext {
        out: dir.clone(),
        seed: 1,
        catalog: &catalog,
        progress: &Silent,
        budget: Budget::Reduced,
        note: &|s| eprintln!("note: {s}"),
    };
    let started = Instant::now();
    let results = tactus_experiments::stability::demo(&ctx)?;
    let took = started.elapsed().as_secs_f64();
    let mut report = Report::new("Paper 001 alone").with_run(Run::this_process(1));
    tactus_report::stability::section(&mut report, &results, &out)?;
    for t in report.sections().iter().flat_map(|s| s.tables()) {
        println!("{}", t.to_terminal());
    }
    let path = report.write(&out)?;
    println!("wrote {}; the experiments took {took:.1} s", path.display());
    Ok(())
}
