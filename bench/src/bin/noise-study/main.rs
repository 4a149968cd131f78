//! `noise-study`: plans the noise-robustness study's stack runs, and writes
//! its report from their summaries. `scripts/bench-noise.sh` drives it:
//! `plan` prints one tab-separated line per run, the script runs those whose
//! summary is missing, then `report`.

mod args;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bench::analysis::{RunResult, analyse, predictions, ranking_changes};
use bench::report::{Inputs, write};
use bench::study::Study;
use wire::cli::{Failure, finish};

use crate::args::{Cli, Command, PlanArgs};

fn main() -> ExitCode {
    match wire::cli::parse::<Cli>("noise-study") {
        Ok(cli) => finish("noise-study", run(&cli)),
        Err(code) => code,
    }
}

fn run(cli: &Cli) -> Result<(), Failure> {
    match &cli.command {
        Command::Plan(a) => plan(a),
        Command::Report { out } => report(out),
    }
}

fn plan(args: &PlanArgs) -> Result<(), Failure> {
    let study = args.study()?;
    let path = args.out.join("study.json");
    if let Ok(old) = Study::load(&path)
        && old != study
    {
        return Err(Failure::input(format!(
            "{}: holds a different study (resume needs the same flags); use another --out or remove it",
            path.display()
        )));
    }
    std::fs::create_dir_all(args.out.join("runs"))
        .map_err(|e| Failure::input(format!("--out {}: cannot create: {e}", args.out.display())))?;
    let text = serde_json::to_string_pretty(&study).map_err(Failure::failed)?;
    std::fs::write(&path, text).map_err(|e| Failure::input(format!("{}: cannot write: {e}", path.display())))?;
    for run in study.runs(&args.out) {
        let c = &study.contenders[run.contender];
        println!(
            "{}\t{}\t{}\t{:e}\t{:e}\t{}\t{}",
            run.id,
            c.file.display(),
            c.velocity.flag(),
            run.level,
            run.level * study.velocity_power_ratio,
            run.seed,
            run.summary.display()
        );
    }
    Ok(())
}

fn report(out: &Path) -> Result<(), Failure> {
    let study = Study::load(&out.join("study.json")).map_err(Failure::input)?;
    let planned = study.runs(out);
    let mut results = Vec::new();
    for run in &planned {
        if let Some(summary) = bench::summary::load(&run.summary).map_err(Failure::input)? {
            results.push(RunResult { planned: run.clone(), summary });
        }
    }
    let predictions = predictions(&study).map_err(Failure::input)?;
    let analysis = analyse(&study, &results, &predictions);
    let recordings = recordings(out);
    let inputs = Inputs {
        study: &study,
        results: &results,
        planned: planned.len(),
        predictions: &predictions,
        analysis: &analysis,
        recordings: &recordings,
    };
    let files = write(out, &inputs).map_err(Failure::input)?;
    let label = |i: usize| study.contenders[i].label.as_str();
    for r in &analysis.rankings {
        let ties: Vec<&str> = r.tied_with_best.iter().map(|&i| label(i)).collect();
        let tie = if ties.is_empty() { String::new() } else { format!(" (not separable from {})", ties.join(", ")) };
        println!("P = {:e}: most robust {}{tie}", r.level, label(r.order[0]));
    }
    for (level, a, b) in ranking_changes(&analysis.rankings) {
        println!("ranking changes at P = {level:e}: {} below, {} from here", label(a), label(b));
    }
    println!(
        "{} of {} runs; wrote {}",
        results.len(),
        planned.len(),
        files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}

/// The `.rrd` files in `out/recordings`, by file name, relative to `out`.
fn recordings(out: &Path) -> Vec<(String, PathBuf)> {
    let mut found: Vec<(String, PathBuf)> = std::fs::read_dir(out.join("recordings"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| PathBuf::from("recordings").join(e.file_name()))
        .filter(|p| p.extension().is_some_and(|x| x == "rrd"))
        .map(|p| (p.file_stem().map(|s| s.to_string_lossy().replace('_', " ")).unwrap_or_default(), p))
        .collect();
    found.sort();
    found
}
