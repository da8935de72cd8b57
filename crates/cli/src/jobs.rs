//! Runs every (scenario, controller) pair on all cores, with one progress bar.

use std::sync::Mutex;

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use usde_sim::{RunResult, Scenario};

/// The results of one scenario, controllers in file order.
pub struct ScenarioResult<'a> {
    pub scenario: &'a Scenario,
    pub runs: Vec<RunResult>,
}

/// Runs every controller of every scenario. A run that diverges or runs away is kept, marked by
/// its status (its trace up to where it stopped); the other runs are untouched. Unless every
/// run diverged (the error, naming the first), a warning for each run that went wrong goes to
/// stderr.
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
    let progress = |n: u64| bar.inc(n);
    let tasks: Vec<Task<RunResult>> = jobs
        .iter()
        .map(|&(i, j)| {
            let progress = &progress;
            Box::new(move || {
                let scenario = &scenarios[i];
                scenario.run_kept(scenario.controllers()[j], progress)
            }) as Task<_>
        })
        .collect();
    let results = parallel(tasks);
    bar.finish_and_clear();
    let mut flat = results.into_iter();
    let mut out = Vec::new();
    for s in scenarios {
        let runs: Vec<RunResult> = s
            .controllers()
            .iter()
            .map(|_| flat.next().expect("one result per job"))
            .collect();
        out.push(ScenarioResult { scenario: s, runs });
    }
    let unfinished = || {
        out.iter()
            .flat_map(|r| r.runs.iter().map(move |run| (r.scenario, run)))
            .filter(|(_, run)| !run.status.is_ok())
    };
    if out
        .iter()
        .all(|r| r.runs.iter().all(|run| run.metrics.is_none()))
    {
        if let Some((s, run)) = unfinished().next() {
            bail!(
                "scenario {} with {}: {}; no run went to the end, so nothing was written",
                s.name(),
                run.controller.name(),
                run.status
            );
        }
    }
    for (s, run) in unfinished() {
        let kept = if run.metrics.is_some() {
            ""
        } else {
            "; its CSV holds what it recorded, and it has no metrics"
        };
        eprintln!(
            "warning: scenario {} with {}: {}{kept}",
            s.name(),
            run.controller.name(),
            run.status
        );
    }
    Ok(out)
}

/// A unit of work for [`parallel`].
pub type Task<'a, T> = Box<dyn FnOnce() -> T + Send + 'a>;

/// Runs `tasks` on as many threads as there are cores; results in task order.
pub fn parallel<T: Send>(tasks: Vec<Task<'_, T>>) -> Vec<T> {
    let n = tasks.len();
    let queue = Mutex::new(tasks.into_iter().enumerate());
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    let workers = std::thread::available_parallelism()
        .map(|c| c.get())
        .unwrap_or(1)
        .min(n.max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let next = queue.lock().map(|mut q| q.next()).ok().flatten();
                let Some((idx, task)) = next else { break };
                let out = task();
                if let Ok(mut r) = results.lock() {
                    r[idx] = Some(out);
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .map(|r| r.expect("every task ran to completion"))
        .collect()
}
