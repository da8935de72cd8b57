//! Runs every (scenario, controller) pair on all cores, with one progress bar.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{anyhow, Result};
use indicatif::{ProgressBar, ProgressStyle};
use usde_sim::{RunResult, Scenario};

/// The results of one scenario, controllers in file order.
pub struct ScenarioResult<'a> {
    pub scenario: &'a Scenario,
    pub runs: Vec<RunResult>,
}

/// Runs every controller of every scenario; the first failure is returned, naming both.
pub fn run_all(scenarios: &[Scenario]) -> Result<Vec<ScenarioResult<'_>>> {
    let jobs: Vec<(usize, usize)> = scenarios
        .iter()
        .enumerate()
        .flat_map(|(i, s)| (0..s.controllers().len()).map(move |j| (i, j)))
        .collect();
    let total: u64 = jobs
        .iter()
        .map(|&(i, _)| scenarios[i].output_samples())
        .sum();
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {msg}")
            .expect("valid template"),
    );
    bar.set_message(format!(
        "{} runs of {}",
        jobs.len(),
        scenarios
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let results: Mutex<Vec<Option<Result<RunResult>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    let next = AtomicUsize::new(0);
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(jobs.len().max(1));
    let progress = |n: u64| bar.inc(n);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let idx = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(i, j)) = jobs.get(idx) else { break };
                let scenario = &scenarios[i];
                let kind = scenario.controllers()[j];
                let result = scenario
                    .run(kind, &progress)
                    .map_err(|e| anyhow!("scenario {} with {}: {e}", scenario.name(), kind.name()));
                results.lock().expect("no worker panics")[idx] = Some(result);
            });
        }
    });
    bar.finish_and_clear();
    let mut flat = results
        .into_inner()
        .expect("no worker panics")
        .into_iter()
        .map(|r| r.expect("every job ran"));
    let mut out = Vec::new();
    for s in scenarios {
        let mut runs = Vec::new();
        for _ in s.controllers() {
            runs.push(flat.next().expect("one result per job")?);
        }
        out.push(ScenarioResult { scenario: s, runs });
    }
    Ok(out)
}
