//! `cldnav campaign`: every scheme on random timed traffic, in parallel, with a progress bar;
//! the scenes, the runs and the table written into a directory.

use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{anyhow, bail, Context, Result};
use cldnav::planner::scheme::Scheme;
use cldnav::sim::campaign::{run_scene, table_markdown, CampaignRun};
use cldnav::sim::closed_loop::RunLimits;
use cldnav::sim::traffic::{scene_toml, TrafficClass};
use indicatif::{ProgressBar, ProgressStyle};

use crate::CampaignArgs;

/// Runs the campaign (see `cldnav campaign --help`) and prints its table.
pub fn campaign(args: CampaignArgs, out: &mut dyn Write) -> Result<bool> {
    let classes = classes(&args.classes)?;
    let schemes = args.scheme.single().map_or(Scheme::ALL.to_vec(), |s| vec![s]);
    let seeds: Vec<u64> = (args.first_seed..args.first_seed.saturating_add(args.seeds)).collect();
    let scenes = args.out.join("scenes");
    std::fs::create_dir_all(&scenes).with_context(|| format!("creating {}", scenes.display()))?;
    for &class in &classes {
        for &seed in &seeds {
            let path = scenes.join(format!("{}-{seed}.toml", class.name()));
            std::fs::write(&path, scene_toml(class, seed)).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let mut jobs: Vec<(TrafficClass, u64, Scheme)> = Vec::new();
    for &class in &classes {
        for &seed in &seeds {
            jobs.extend(schemes.iter().map(|&scheme| (class, seed, scheme)));
        }
    }
    let limits = RunLimits { prediction: !args.no_prediction, ..RunLimits::default() };
    let threads = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let runs = run_all(&jobs, &limits, threads)?;
    let json = args.out.join("campaign.json");
    std::fs::write(&json, serde_json::to_vec_pretty(&runs)?).with_context(|| format!("writing {}", json.display()))?;
    let table = table_markdown(&runs);
    let md = args.out.join("campaign.md");
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    eprintln!("wrote {}, {} and {}/", json.display(), md.display(), scenes.display());
    write!(out, "{table}")?;
    Ok(true)
}

fn classes(names: &[String]) -> Result<Vec<TrafficClass>> {
    if names.is_empty() {
        return Ok(TrafficClass::ALL.to_vec());
    }
    names
        .iter()
        .map(|n| {
            TrafficClass::parse(n).ok_or_else(|| {
                let all: Vec<&str> = TrafficClass::ALL.iter().map(|c| c.name()).collect();
                anyhow!("unknown traffic class \"{n}\" (one of {})", all.join(", "))
            })
        })
        .collect()
}

/// Every job on `threads` threads, in job order, with a progress bar on stderr.
fn run_all(jobs: &[(TrafficClass, u64, Scheme)], limits: &RunLimits, threads: usize) -> Result<Vec<CampaignRun>> {
    let bar = ProgressBar::new(jobs.len() as u64).with_style(
        ProgressStyle::with_template("campaign [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta}) {msg}")
            .map_err(|e| anyhow!("progress bar template: {e}"))?
            .progress_chars("=> "),
    );
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<CampaignRun, String>>>> = Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(class, seed, scheme)) = jobs.get(k) else { break };
                let r = run_scene(class, seed, scheme, limits).map_err(|e| format!("{}-{seed}: {e}", class.name()));
                if let Ok(run) = &r {
                    if let Some(c) = &run.contact {
                        let line = format!(
                            "{} {}-{seed}: contact with obstacle {} at {:.1} s, {}",
                            scheme.name(),
                            class.name(),
                            c.obstacle,
                            c.contact_time_s,
                            if c.avoidable { "avoidable" } else { "unavoidable" }
                        );
                        if bar.is_hidden() {
                            eprintln!("{line}");
                        } else {
                            bar.println(line);
                        }
                    }
                }
                if let Ok(mut all) = results.lock() {
                    if let Some(slot) = all.get_mut(k) {
                        *slot = Some(r);
                    }
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    let all = results.into_inner().map_err(|_| anyhow!("a campaign thread panicked"))?;
    let mut runs = Vec::with_capacity(all.len());
    for r in all {
        match r {
            Some(Ok(run)) => runs.push(run),
            Some(Err(e)) => bail!("scene refused: {e}"),
            None => bail!("a campaign thread panicked"),
        }
    }
    Ok(runs)
}
