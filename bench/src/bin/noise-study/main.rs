//! `noise-study`: plans the noise-robustness study's stack runs, makes the
//! timing traces its lockstep runs replay, and writes its report from their
//! summaries. `scripts/bench-noise.sh` drives it: `plan` prints one
//! tab-separated line per run, the script runs the wall runs whose summary
//! is missing, then `timing`, then the other runs, then `report`.

mod args;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bench::analysis::{Predictor, RunResult, analyse, predictions, ranking_changes};
use bench::report::{Inputs, write};
use bench::study::{INGREDIENTS, Study, Timing};
use plant_proc::timing::{Ingredients, TimingTrace, fit, synthesize};
use wire::cli::{Failure, finish};
use wire::timing_model::{Distribution, Misses, TimingModel};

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
        Command::Timing { out } => timing(out),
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
    for sub in ["runs", "traces"] {
        std::fs::create_dir_all(args.out.join(sub))
            .map_err(|e| Failure::input(format!("--out {}: cannot create: {e}", args.out.display())))?;
    }
    let text = serde_json::to_string_pretty(&study).map_err(Failure::failed)?;
    std::fs::write(&path, text).map_err(|e| Failure::input(format!("{}: cannot write: {e}", path.display())))?;
    let dash = |p: &Option<PathBuf>| p.as_ref().map_or("-".into(), |p| p.display().to_string());
    for run in study.runs(&args.out) {
        let c = &study.contenders[run.contender];
        println!(
            "{}\t{}\t{}\t{:e}\t{:e}\t{}\t{}\t{}\t{}\t{}",
            run.id,
            c.file.display(),
            c.velocity.flag(),
            run.level,
            run.level * c.velocity_power_ratio,
            run.seed,
            run.summary.display(),
            study.experiments[run.experiment].timing.mode(),
            dash(&run.timing_out),
            dash(&run.replay)
        );
    }
    Ok(())
}

/// The study's timing model: its file, or the one fitted to its wall
/// traces (written to `out/timing-model.toml`), or `None` if it has no
/// wall trace yet.
fn timing_model(study: &Study, out: &Path, refit: bool) -> Result<Option<TimingModel>, Failure> {
    if let Some(path) = &study.timing_model {
        return Ok(Some(TimingModel::load(path)?));
    }
    let path = out.join("timing-model.toml");
    if !refit {
        return Ok(path.is_file().then(|| TimingModel::load(&path)).transpose()?);
    }
    let walls: Vec<PathBuf> = study
        .runs(out)
        .into_iter()
        .filter(|r| study.experiments[r.experiment].timing == Timing::Wall && r.summary.is_file())
        .filter_map(|r| r.timing_out)
        .filter(|p| p.is_file())
        .collect();
    if walls.is_empty() {
        return Ok(None);
    }
    let traces: Vec<TimingTrace> = walls.iter().map(|p| TimingTrace::load(p)).collect::<Result<_, _>>()?;
    let ticks: u64 = traces.iter().map(TimingTrace::ticks).sum();
    let note = format!("fitted to the {} wall runs' traces of {} ({ticks} ticks)", traces.len(), out.display());
    let model = fit(&traces.iter().collect::<Vec<_>>(), note);
    std::fs::write(&path, model.to_toml_string()).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    Ok(Some(model))
}

fn timing(out: &Path) -> Result<(), Failure> {
    let study = Study::load(&out.join("study.json")).map_err(Failure::input)?;
    let model = timing_model(&study, out, true)?;
    let ticks = (study.duration_s * study.rate_hz).round() as u64;
    let rate = study.rate_hz.round() as u32;
    let mut made = 0;
    for (t, seed, path) in study.synthesized(out) {
        if path.is_file() {
            continue;
        }
        let trace = match &t {
            Timing::Model { scale, without } => {
                let model =
                    model.as_ref().ok_or_else(|| Failure::input("no timing model: the wall runs left no traces"))?;
                let off = |name: &str| without.iter().any(|w| w == name);
                let ingredients = Ingredients {
                    jitter: !off(INGREDIENTS[0]),
                    misses: !off(INGREDIENTS[1]),
                    stalls: !off(INGREDIENTS[2]),
                    lost: !off(INGREDIENTS[3]),
                };
                synthesize(model, *scale, ingredients, rate, ticks, seed)
            }
            Timing::Misses { probability } => {
                let misses = TimingModel {
                    note: String::new(),
                    latency_us: Distribution::constant(0.0),
                    misses: Some(Misses { probability: *probability, late_by_us: Distribution::constant(0.0) }),
                    stalls: None,
                };
                synthesize(&misses, 1.0, Ingredients::ALL, rate, ticks, seed)
            }
            _ => continue,
        };
        std::fs::write(&path, trace.to_text()).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
        made += 1;
    }
    let note = model.as_ref().map_or("no timing model".into(), |m| m.note.clone());
    wire::say!("noise-study: {made} timing traces synthesized; model: {note}");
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
    let model = timing_model(&study, out, false)?;
    let predictor = Predictor::new(&study).map_err(Failure::input)?;
    let predictions = predictions(&study, &predictor, model.as_ref());
    let analysis = analyse(&study, &results, &predictions);
    let recordings = recordings(out);
    let inputs = Inputs {
        study: &study,
        results: &results,
        planned: planned.len(),
        analysis: &analysis,
        model_note: model.as_ref().map_or("none yet".into(), |m| m.note.clone()),
        recordings: &recordings,
    };
    let files = write(out, &inputs).map_err(Failure::input)?;
    let label = |i: usize| study.contenders[i].label.as_str();
    for r in analysis.rankings.iter().filter(|r| !inputs.runs_of(r.experiment, r.level).is_empty()) {
        let ties: Vec<&str> = r.tied_with_best.iter().map(|&i| label(i)).collect();
        let tie = if ties.is_empty() { String::new() } else { format!(" (not separable from {})", ties.join(", ")) };
        println!(
            "{}, P = {:e}: most robust {}{tie}",
            study.experiments[r.experiment].timing.label(),
            r.level,
            label(r.order[0])
        );
    }
    for (e, level, a, b) in ranking_changes(&analysis.rankings) {
        println!("{}: from P = {level:e} on, {} overtakes {}", study.experiments[e].timing.label(), label(b), label(a));
    }
    for c in bench::crossover::crossings(&inputs) {
        let show = |p: Option<f64>| p.map_or("not within the probabilities run".into(), |p| format!("at p = {p:.2e}"));
        println!(
            "crossover: {} overtakes {} {} (prediction), {} (runs)",
            label(c.pdp),
            label(c.rival),
            show(c.predicted),
            show(c.measured)
        );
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
