//! `cornerbot run SCENARIO`: one headless physics run — back end, behaviours, mapper, recorder —
//! with a short summary, and map.svg, belief.svg, result.json and run.mcap in an output folder.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use testbed::corner_truth::CornerTruth;
use testbed::hal::source::shown;
use testbed::map_svg::{MapPicture, MapVertex};
use testbed::mapper::MapperEvent;
use testbed::physics_run::{
    run_physics_observed, PhysicsRunParams, PhysicsRunResult, TrajectoryPoint,
};
use testbed::record::{RecordSetup, RunRecorder};
use testbed::scenario::Scenario;
use testbed::trace::belief_chart;
use testbed::Outcome;

use crate::cli::RunArgs;
use crate::observer::CliObserver;

pub fn run(args: RunArgs) -> Result<()> {
    let scenario_file = crate::physics_sweep::one_scenario(&args.scenario, "run")?;
    let mut scenario = crate::physics_sweep::load_scenario(&scenario_file, "loading")?;
    if let Some(seed) = args.seed {
        scenario = scenario.with_seed(seed);
    }
    if let Some(name) = &args.noise {
        let profile = crate::physics_sweep::noise_profile(name, "")?;
        scenario = scenario.with_noise(profile);
    }
    scenario = scenario
        .with_mapper_overrides(&args.mapper)
        .with_context(|| format!("scenario {}", shown(&scenario_file)))?;
    let out = match &args.out {
        Some(out) => out.clone(),
        None => default_out(&scenario, args.noise.as_deref(), &args.mapper)?,
    };
    let outputs = OUTPUTS.map(|f| out.join(f));
    let log_path = (!args.no_log).then(|| args.log.clone().unwrap_or_else(|| out.join("run.mcap")));
    // Before anything is made: a command line the log cannot record is refused, not a panic.
    let command_line = log_path
        .is_some()
        .then(crate::observer::command_line)
        .transpose()?;
    if let Some(log) = &log_path {
        // Checked before anything is written: the log must not replace the run's own inputs or
        // outputs, nor any file that is not an earlier log.
        let mut others: Vec<(&Path, &str)> = vec![
            (&scenario_file, "the scenario file"),
            (&scenario.robot_path, "the scenario's robot file"),
        ];
        if let Some(w) = &scenario.world_path {
            others.push((w, "the scenario's world file"));
        }
        others.extend(
            outputs
                .iter()
                .map(|p| (p.as_path(), "one of the run's outputs")),
        );
        crate::files::check_log_target(log, "--log", &others)?;
        warn_of_a_big_log(&scenario);
    }
    // A run refused or failed before it wrote anything (another run holds the log, a robot file
    // that cannot be read) leaves no empty folders behind.
    let _made = crate::files::MadeFolders::create("--out", &out)?;
    let params = PhysicsRunParams::default();

    let recorder = match &log_path {
        Some(path) => {
            let mut setup = RecordSetup::for_scenario_file(
                &scenario_file,
                &scenario,
                &params,
                command_line.unwrap_or_default(),
            )?;
            setup.compression = args.log_compression.into();
            // Kept, once the log is there, by the log in it.
            let _log_folders = crate::files::MadeFolders::parents_of("--log", path)?;
            Some(
                RunRecorder::create(path, setup)
                    .with_context(|| format!("creating {}", shown(&path)))?,
            )
        }
        None => None,
    };
    // The earlier run's outputs in this folder go now, not when they are replaced at the end: a
    // run that then fails (a full disk, a physics error) must not leave another run's result
    // beside its own log. (A refused run, above, has touched nothing.)
    for f in &outputs {
        match std::fs::remove_file(f) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(e).with_context(|| format!("removing the earlier {}", shown(&f)));
            }
            _ => {}
        }
    }
    let mut observer = CliObserver::new(recorder, false)?;
    let started = std::time::Instant::now();
    let result = run_physics_observed(&scenario, &params, &mut observer);
    let wall = started.elapsed().as_secs_f64();
    // Which true corner each corner is goes into the log too, so that a re-evaluation of it
    // scores its own decision; then finish the log whatever happened, so nothing recorded is
    // lost.
    let truth = match &result {
        Ok(r) => observer.record_corner_truth(&CornerTruth {
            stopped: r.end == testbed::physics_run::EndReason::Stopped,
            ..CornerTruth::of(&r.corners, r.corners_per_lap as usize)
        }),
        Err(_) => Ok(()),
    };
    let finished = observer.finish();
    let finished = truth.and(finished);
    let result = result.with_context(|| format!("running {}", shown(&scenario_file)));
    if let Err(e) = finished {
        let e = e.context(format!(
            "the run's results ({}) were not written",
            OUTPUTS.join(", ")
        ));
        return Err(match result {
            // Both said: the run's own error would otherwise be lost behind the log's.
            Err(run) => e.context(format!("{run:#}")),
            Ok(_) => e,
        });
    }
    let result = result?;

    // β the mapper actually ran with (scenario or profile may set it).
    let beta = observer
        .mapper_params
        .as_ref()
        .map_or(testbed::MapperParams::default().beta, |p| p.beta);
    let [map_svg, belief_svg, result_json] = &outputs;
    // Streamed, not built as one string first: a 10-hour run's result is ~100 MB of JSON.
    write_json(result_json, &result)?;
    write(
        map_svg,
        &map_picture(&scenario, &result, &observer.events).to_svg(),
    )?;
    let title = format!(
        "{} — seed {}, noise {}",
        scenario.name, scenario.seed, result.noise
    );
    write(
        belief_svg,
        &belief_chart(observer.events.iter().map(|(s, e)| (*s, e)), &title, beta).to_svg(),
    )?;

    if args.json {
        crate::output::print_json(&result)?;
    }
    eprint!("{}", summary(&scenario, &result, wall));
    for f in &outputs {
        eprintln!("wrote {}", shown(&f));
    }
    if let Some(p) = &log_path {
        eprintln!("wrote {} (cornerbot inspect / replay it)", shown(&p));
    }
    Ok(())
}

/// The files a run writes into its output folder besides the log.
const OUTPUTS: [&str; 3] = ["map.svg", "belief.svg", "result.json"];

/// The output folder when `--out` is not given: out/run-SCENARIO-seedN, and the profile's name
/// when `--noise` is given, so runs under different profiles do not overwrite each other, then
/// each `--mapper` setting as `scenario`'s mapper holds it (`folder_settings`).
fn default_out(scenario: &Scenario, noise: Option<&str>, mapper: &[String]) -> Result<PathBuf> {
    let mut name = format!("run-{}-seed{}", folder_part(&scenario.name), scenario.seed);
    // `paper:8` → `paper-8`: no `:` in a folder name (it is a separator on some systems).
    // Each setting given on the command line names the folder, so that runs of one scenario
    // under different settings do not replace each other's outputs; in one spelling and order,
    // so that equal settings share a folder (`beta=0.9990` is `beta=0.999`) and a blank in
    // `beta= 0.999` does not read as a minus sign.
    let params = scenario.mapper.clone().unwrap_or_default();
    let mapper = testbed::mapper_overrides::folder_settings(&params, mapper);
    for part in noise.map(str::to_owned).into_iter().chain(mapper) {
        name += &format!("-{}", part.replace([':', '/', '\\', ' '], "-"));
    }
    // NAME_MAX of Linux (and most file systems): a longer name fails as the folder is made.
    const NAME_MAX: usize = 255;
    if name.len() > NAME_MAX {
        bail!(
            "the default output folder's name (out/run-SCENARIO-seedN, then -KEY=VALUE for each \
             --mapper) would be {} bytes long, more than a file name may have ({NAME_MAX}); \
             name the folder with --out DIR",
            name.len()
        );
    }
    Ok(Path::new("out").join(name))
}

/// `name` (a scenario's or world's, from its file) as part of one folder name: a `/` or `\`
/// in it would make folders, and `x/../../..` would put the output outside `out/`.
pub(crate) fn folder_part(name: &str) -> String {
    name.replace(['/', '\\'], "-")
}

fn summary(scenario: &Scenario, r: &PhysicsRunResult, wall_s: f64) -> String {
    let outcome = match r.outcome {
        Outcome::Correct => "correct loop closing",
        Outcome::IncorrectAccepted => "INCORRECT hypothesis accepted (false alarm)",
        Outcome::CorrectNeverMade => "correct hypothesis never made",
        Outcome::Undecided => "undecided",
    };
    let mut s = format!(
        "scenario {} (seed {}, noise {}): {outcome}; ended by {:?}\n",
        scenario.name, r.seed, r.noise, r.end
    );
    if let Some(d) = r.start_follow_distance {
        s += &format!(
            "note: started {} m from the wall, which the behaviour follows at {} m \
             (the scenario's start: Auto(follow_distance: …))\n",
            testbed::hal::source::num(d),
            testbed::hal::source::num(r.behavior.follow_distance)
        );
    }
    if let Some(a) = &r.accepted {
        s += &format!(
            "accepted v{} = v0 at v{} (Bel {:.4}) after {:.1} s and {:.1} m\n",
            a.vertex, a.at_vertex, a.belief, a.time_s, a.distance_m
        );
    }
    s += &format!(
        "corners: {} detected, precision {:.3}, recall {:.3} ({} missed, {} spurious); {} made\n",
        r.detection.detected,
        r.detection.precision,
        r.detection.recall,
        r.detection.missed,
        r.detection.spurious,
        match r.hypotheses_made {
            1 => "1 hypothesis".to_owned(),
            n => format!("{n} hypotheses"),
        }
    );
    // A turn is scored only between two consecutive true corners both detected.
    let turns = match r.edges.turns {
        0 => "no turn between consecutive detected corners to score".to_owned(),
        _ => format!("turn error RMS {:.1}°", r.edges.turn_rms_deg),
    };
    s += &format!(
        "odometry: edge length error RMS {:.1} %, {turns}; wall contacts {}\n",
        100.0 * r.edges.rms_relative,
        r.wall_contacts
    );
    s += &format!(
        "{:.1} s simulated ({:.1} laps, {:.1} m) in {:.2} s wall time\n",
        r.time_s, r.laps, r.distance_m, wall_s
    );
    // Laps and the lap limit count matched corners, so a run that matched none reports 0 laps
    // however far it went: say why.
    let perimeter = scenario
        .world
        .circuit(&scenario.circuit)
        .map_or(f64::INFINITY, |c| c.perimeter());
    if r.detection.correct == 0 && r.distance_m > perimeter {
        s += &format!(
            "warning: no corner of the world was detected in {:.1} m (the circuit is {:.1} m \
             around), so laps and the lap limit could not be counted (the corners passed count \
             as missed); the \
             behaviours are tuned for right-angled corners and may follow shallow ones \
             (such as 135° vertices) round as one wall\n",
            r.distance_m, perimeter
        );
    }
    s
}

/// The map picture: walls, trajectories, the topological map as the mapper estimates it,
/// hypotheses.
fn map_picture<'a>(
    scenario: &'a Scenario,
    r: &PhysicsRunResult,
    events: &[(u32, MapperEvent)],
) -> MapPicture<'a> {
    let odometry_at = |t: f64| -> Option<&TrajectoryPoint> {
        r.trajectory
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
    };
    // The mapper's vertex poses are relative to v_0 (its chain of measured lengths and turns,
    // heading 0 along the edge leaving v_0); place them in the world by the odometry pose at
    // v_0's corner event, so the picture shows the map the mapper reasons about.
    let v0 = r.corners.iter().find(|c| c.vertex == 0);
    let origin = v0
        .and_then(|c| odometry_at(c.event.time))
        .map(|p| p.odometry);
    let vertices = match (v0, origin) {
        (Some(c0), Some(o)) => {
            let (sin, cos) = o.theta.sin_cos();
            let place = |x: f64, y: f64| [o.x + cos * x - sin * y, o.y + sin * x + cos * y];
            std::iter::once(MapVertex {
                index: 0,
                kind: c0.event.kind,
                position: place(0.0, 0.0),
            })
            .chain(events.iter().filter_map(|(_, e)| match e {
                MapperEvent::Vertex {
                    vertex, kind, pose, ..
                } => Some(MapVertex {
                    index: vertex.0,
                    kind: *kind,
                    position: place(pose[0], pose[1]),
                }),
                _ => None,
            }))
            .collect()
        }
        _ => Vec::new(),
    };
    let hypotheses = events
        .iter()
        .filter_map(|(_, e)| match e {
            MapperEvent::HypothesisMade { vertex, start, .. } => Some((vertex.0, start.0)),
            _ => None,
        })
        .collect();
    MapPicture {
        title: format!(
            "{} — seed {}, noise {}: {:?}",
            scenario.name, r.seed, r.noise, r.outcome
        ),
        world: Some(&scenario.world),
        truth: r
            .trajectory
            .iter()
            .map(|p| [p.truth.x, p.truth.y])
            .collect(),
        odometry: r
            .trajectory
            .iter()
            .map(|p| [p.odometry.x, p.odometry.y])
            .collect(),
        vertices,
        hypotheses,
        accepted: r
            .accepted
            .as_ref()
            .map(|a| ((a.vertex, 0), r.outcome == Outcome::Correct)),
    }
}

/// Written whole or not at all ([`crate::files::write_whole`]): a full disk never leaves a
/// result.json cut in the middle.
fn write_json(path: &Path, value: &PhysicsRunResult) -> Result<()> {
    crate::files::write_whole(path, |out| {
        serde_json::to_writer_pretty(&mut *out, value).map_err(std::io::Error::from)?;
        Ok(out.write_all(b"\n")?)
    })
}

fn write(path: &Path, text: &str) -> Result<()> {
    crate::files::write_whole(path, |out| Ok(out.write_all(text.as_bytes())?))
}

/// A log above this many bytes is announced before the run starts.
pub(crate) const BIG_LOG_BYTES: f64 = 1e9;

/// Say before the run when its time limit allows a log of more than [`BIG_LOG_BYTES`] (the
/// bundled scenarios stay far below: the corridor's 6400 s at most ~250 MB), so that a long run
/// does not fill a disk unannounced; the run itself goes ahead.
fn warn_of_a_big_log(scenario: &Scenario) {
    let config = scenario.physics_config();
    let bytes = config.max_log_bytes();
    if bytes > BIG_LOG_BYTES {
        eprintln!(
            "note: max_time_s {} s allows a log of up to about {:.1} GB (~{:.0} kB per simulated \
             second) if the run goes on to its limit; --no-log records none, \
             --log-compression lz4 a quarter of it",
            config.max_time_s,
            bytes / 1e9,
            bytes / config.max_time_s / 1e3
        );
    }
}
