//! `cldnav fit`: models from data (docs/fitting.md): channel and learning fits written into
//! scenario copies, the LoS/NLoS regions drawn, synthetic samples generated.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use cldnav::fit::channel::{fit_channel, SensorLayout};
use cldnav::fit::generate::{check_sensors_match, generate_samples, GenerateOptions};
use cldnav::fit::learning::fit_learning;
use cldnav::fit::regions::{agreement, probe_grid, Floor};
use cldnav::fit::regions_svg::regions_svg;
use cldnav::fit::samples::{format_channel_samples, parse_channel_samples, parse_learning_results};
use cldnav::fit::scenario_copy::{write_channel_fit, write_learning_fit};
use cldnav::scenario::{load_text, Scenario};

use crate::edge::{load, read, write};
use crate::{FitCommand, GenSamplesArgs};

/// Runs one fit subcommand.
pub fn fit(what: FitCommand, out: &mut dyn Write) -> Result<bool> {
    match what {
        FitCommand::Channel { scenario, samples, out: copy } => channel(&scenario, &samples, copy.as_deref(), out)?,
        FitCommand::Learning { results, scenario, out: copy } => {
            learning(&results, scenario.as_deref(), copy.as_deref(), out)?
        }
        FitCommand::Regions { scenario, out: svg } => regions(&scenario, &svg, out)?,
        FitCommand::GenSamples(args) => gen_samples(&args, out)?,
    }
    Ok(true)
}

fn layouts(sc: &Scenario, floor: &Floor) -> Result<Vec<SensorLayout>> {
    sc.mission.sensors.iter().map(|s| Ok(SensorLayout::of(s, sc, floor)?)).collect()
}

fn channel(scenario: &str, samples: &Path, copy: Option<&Path>, out: &mut dyn Write) -> Result<()> {
    let sc = load(scenario)?;
    let data = parse_channel_samples(&read(samples)?, &sc.mission.sensors)
        .with_context(|| format!("in {}", samples.display()))?;
    let floor = Floor::of_scenario(&sc);
    let layouts = layouts(&sc, &floor)?;
    let fits = fit_channel(&data, &sc.mission.sensors, &layouts, &sc.mission.link);
    write!(out, "{}", cldnav::fit::channel::format_report(&fits, &sc.mission.sensors))?;
    if let Some(copy) = copy {
        write(copy, &write_channel_fit(&load_text(scenario)?, &fits, &layouts)?)?;
        let written = fits.iter().filter(|g| g.writable().is_some()).count();
        writeln!(out, "wrote {}: {written} of {} fits", copy.display(), fits.len())?;
    }
    Ok(())
}

fn learning(results: &Path, scenario: Option<&str>, copy: Option<&Path>, out: &mut dyn Write) -> Result<()> {
    let data = parse_learning_results(&read(results)?).with_context(|| format!("in {}", results.display()))?;
    let fits = fit_learning(&data);
    write!(out, "{}", cldnav::fit::learning::format_report(&fits))?;
    if let (Some(scenario), Some(copy)) = (scenario, copy) {
        write(copy, &write_learning_fit(&load_text(scenario)?, &fits)?)?;
        let written = fits.iter().filter(|m| m.writable().is_some()).count();
        writeln!(out, "wrote {}: {written} of {} models", copy.display(), fits.len())?;
    }
    Ok(())
}

fn regions(scenario: &str, svg: &Path, out: &mut dyn Write) -> Result<()> {
    let sc = load(scenario)?;
    let floor = Floor::of_scenario(&sc);
    let layouts = layouts(&sc, &floor)?;
    let (nx, ny) = probe_grid(&floor);
    let agreements: Vec<_> = sc
        .mission
        .sensors
        .iter()
        .zip(&layouts)
        .map(|(s, l)| agreement(s.position, &l.regions, &sc.obstacles, &floor, nx, ny))
        .collect();
    for ((s, l), a) in sc.mission.sensors.iter().zip(&layouts).zip(&agreements) {
        let source = if l.derived { "derived" } else { "from the scenario" };
        writeln!(
            out,
            "sensor {}: {} regions {source}; {} of {} probes NLoS by ray cast; {} disagree with the regions",
            s.name,
            l.regions.len(),
            a.nlos,
            a.probes,
            a.disagreements
        )?;
    }
    write(svg, &regions_svg(&sc, &floor, &layouts, &agreements))?;
    writeln!(out, "wrote {}", svg.display())?;
    Ok(())
}

fn gen_samples(args: &GenSamplesArgs, out: &mut dyn Write) -> Result<()> {
    let sc = load(&args.scenario)?;
    let truth = args.truth.as_deref().map(load).transpose()?.unwrap_or_else(|| sc.clone());
    check_sensors_match(&truth.mission.sensors, &sc.mission.sensors)?;
    let (n, noise_db, seed) = (args.n, args.noise_db, args.seed);
    let opts = GenerateOptions { n, noise_db, seed, floor: Floor::of_scenario(&sc) };
    let samples = generate_samples(&truth, &opts)?;
    write(&args.out, &format_channel_samples(&samples, &truth.mission.sensors))?;
    writeln!(out, "wrote {n} samples ({noise_db} dB shadowing, seed {seed}) to {}", args.out.display())?;
    Ok(())
}
