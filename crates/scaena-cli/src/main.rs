//! `scaena`: the command-line tool. Thin: parse arguments, read files, call
//! the library, write outputs atomically.

mod animate;
mod bench;
mod io;
mod progress;
mod sweep;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

const EXAMPLES: &str = "\
Examples:
  scaena reproduce                      reproduce the note's scenarios A, B, C into ./scaena-out
  scaena render note-b --size 800x400   render a preset at a higher resolution
  scaena render scenes/note_c.toml --out out/c --json
  scaena check my_stage.toml            validate a scene file
  scaena serve note-b                   open the interactive Lab at http://127.0.0.1:8135/
  scaena export-lab note-b              the Lab as one offline file, scaena-lab.html
  scaena presets                        list the built-in scenes
  scaena bench --quick                  measure render speed against the naive loop";

#[derive(Parser)]
#[command(name = "scaena", version, about = "SCAENA — a physically based stage-lighting laboratory", after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the note's three scenarios: results JSON, figures, report.
    #[command(
        after_help = "Example:\n  scaena reproduce --out repro\n\nWrites buehnenlicht_results.json, buehnenlicht_A_single.svg, buehnenlicht_B_3point.svg,\nbuehnenlicht_C_RGB.svg, report.md and report.html into the output folder."
    )]
    Reproduce {
        /// Output folder (created; files in it are replaced atomically).
        #[arg(long, default_value = "scaena-out")]
        out: PathBuf,
        /// Print the results JSON to stdout as well.
        #[arg(long)]
        json: bool,
    },
    /// Render a scene: PNG, .npy, results JSON and an SVG figure (CSV on request).
    #[command(
        after_help = "Examples:\n  scaena render note-a\n  scaena render scenes/note_b.toml --size 200x100 --subsources 64 --out out/b\n  scaena render note-c --formats png,csv\n  scaena render my.json --json > results.json\n  scaena render note-b --figure-view false-colour --figure-range p99\n  scaena render note-b --figure-view visibility --figure-source key\n  scaena render note-a --figure-view false-colour --isolux 0.1,0.2,0.5"
    )]
    Render {
        /// A scene file (.toml or .json) or a preset name (see `scaena presets`).
        scene: String,
        /// Output folder.
        #[arg(long, default_value = "scaena-out")]
        out: PathBuf,
        /// Resolution WxH of the first surface (others scale with it).
        #[arg(long)]
        size: Option<String>,
        /// Number of sub-sources of every soft source and panel.
        #[arg(long)]
        subsources: Option<u64>,
        /// Print the results JSON to stdout.
        #[arg(long)]
        json: bool,
        /// The outputs to write, comma-separated.
        #[arg(long, value_enum, value_delimiter = ',', default_value = commands::DEFAULT_FORMATS)]
        formats: Vec<commands::Format>,
        /// Treat warnings (a valid scene that is probably wrong) as errors:
        /// exit 2 and write nothing.
        #[arg(long)]
        deny_warnings: bool,
        #[command(flatten)]
        figure: commands::FigureArgs,
    },
    /// Validate a scene file, say what is wrong and warn of what is probably wrong.
    #[command(after_help = "Example:\n  scaena check scenes/note_b.toml --deny-warnings")]
    Check {
        /// A scene file (.toml or .json) or a preset name.
        scene: String,
        /// Treat warnings as errors (exit 2).
        #[arg(long)]
        deny_warnings: bool,
    },
    /// Measure render speed against the naive reference loop and print a table.
    #[command(
        after_help = "Examples:\n  scaena bench           the full table (takes a few minutes)\n  scaena bench --quick   small sizes only"
    )]
    Bench {
        /// Small sizes only (seconds instead of minutes).
        #[arg(long)]
        quick: bool,
    },
    /// Vary fields of a scene, measure each run, plot against the law.
    #[command(
        after_help = "Examples:\n  scaena sweep note-a --vary source.lamp.position_m.z=1:4:7 --measure E:wall:0,1.5\n  scaena sweep note-b --vary source.key.diameter_m=0.05:0.6:8 --measure penumbra_width:key,shadow_area:key\n  scaena sweep experiments/inverse_square.toml\n\nPATH names a field by the item's label or index (source.key.diameter_m,\nsource[0].position_m.z, occluder.person.position_m.x, settings.epsilon_m2).\nWrites sweep.csv, sweep.svg, sweep.png and sweep.md into the output folder."
    )]
    Sweep {
        /// A scene file or preset, or a sweep file (TOML with `[[vary]]`).
        target: String,
        /// PATH=START:END:STEPS (repeat for a grid).
        #[arg(long)]
        vary: Vec<String>,
        /// Vary the fields together instead of over their grid.
        #[arg(long)]
        zip: bool,
        /// Measures, comma separated (E:wall:0,1.5, penumbra_width:key, U0, verdict, ...).
        #[arg(long)]
        measure: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "scaena-out")]
        out: PathBuf,
        /// Resolution WxH of the first surface in every run.
        #[arg(long)]
        size: Option<String>,
        /// Number of sub-sources of every soft source and panel.
        #[arg(long)]
        subsources: Option<u64>,
    },
    /// Play a scene's keyframes: each frame's surface images and a CSV of the measures over time.
    #[command(
        after_help = "Examples:\n  scaena animate scenes/followspot_walk.toml --fps 5 --out walk\n  scaena animate scenes/followspot_walk.toml --frames 9 --seconds 4\n\nWrites SCENE_SURFACE_0000.png, ... per frame (and SCENE_view_CAMERA_0000.png,\n... per [[camera]]), an animated PNG of each (SCENE_SURFACE_animated.png,\none frame every 1/fps s, looping) and SCENE_frames.csv (time, illuminance\non the performer, shadow area of each source, verdict)."
    )]
    Animate {
        /// A scene file (.toml or .json) with `[[keyframe]]` tables, or a preset name.
        scene: String,
        /// Number of frames, evenly from 0 to --seconds (both included).
        #[arg(long)]
        frames: Option<usize>,
        /// Frames per second (default 10 when --frames is not given).
        #[arg(long)]
        fps: Option<f64>,
        /// Length, s. Default: the time of the last keyframe.
        #[arg(long)]
        seconds: Option<f64>,
        /// Output folder (created; files in it are replaced atomically).
        #[arg(long, default_value = "scaena-out")]
        out: PathBuf,
        /// Resolution WxH of the first surface (others scale with it).
        #[arg(long)]
        size: Option<String>,
    },
    /// List the built-in scenes.
    Presets,
    /// List the named gels.
    Gels,
    /// Start the interactive SCAENA Lab page on a local server.
    #[command(
        after_help = "Example:\n  scaena serve note-b --port 8135\n  then open http://127.0.0.1:8135/"
    )]
    Serve {
        /// Scene to open with (file or preset). Default note-b.
        scene: Option<String>,
        #[arg(long, default_value_t = 8135)]
        port: u16,
        /// Address to bind. Only loopback unless you pass --allow-remote.
        #[arg(long, default_value = "127.0.0.1")]
        bind: String,
        /// Allow binding to a non-loopback address.
        #[arg(long)]
        allow_remote: bool,
    },
    /// Write the Lab as one HTML file that opens from disk, offline.
    #[command(
        after_help = "Example:\n  scaena export-lab note-b --out scaena-lab.html\n\nThe file holds the page, its scripts and the engine (the scaena library as\nWebAssembly): open it in a browser, or put it on any static web host."
    )]
    ExportLab {
        /// Scene to open with (file or preset). Default note-b.
        scene: Option<String>,
        /// The file to write.
        #[arg(long, default_value = "scaena-lab.html")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}

fn parse_size(s: &str) -> Result<(u64, u64)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size must look like 800x400, got \"{s}\""))?;
    let w: u64 = w
        .trim()
        .parse()
        .with_context(|| format!("--size: width \"{w}\" is not a whole number"))?;
    let h: u64 = h
        .trim()
        .parse()
        .with_context(|| format!("--size: height \"{h}\" is not a whole number"))?;
    Ok((w, h))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Reproduce { out, json } => commands::reproduce(&out, json),
        Command::Render {
            scene,
            out,
            size,
            subsources,
            json,
            formats,
            deny_warnings,
            figure,
        } => {
            let size = size.as_deref().map(parse_size).transpose()?;
            commands::render_cmd(
                &scene,
                &out,
                size,
                subsources,
                json,
                &formats,
                deny_warnings,
                &figure,
            )
        }
        Command::Check {
            scene,
            deny_warnings,
        } => commands::check(&scene, deny_warnings),
        Command::Sweep {
            target,
            vary,
            zip,
            measure,
            out,
            size,
            subsources,
        } => sweep::run(sweep::Args {
            target,
            vary,
            zip,
            measure,
            out,
            size: size.as_deref().map(parse_size).transpose()?,
            subsources,
        }),
        Command::Animate {
            scene,
            frames,
            fps,
            seconds,
            out,
            size,
        } => animate::run(animate::Args {
            scene,
            frames,
            fps,
            seconds,
            out,
            size: size.as_deref().map(parse_size).transpose()?,
        }),
        Command::Bench { quick } => {
            print!("{}", bench::run(quick)?);
            Ok(())
        }
        Command::Presets => {
            for p in scaena::presets::PRESETS {
                println!("{:<16} {}", p.name, p.summary);
            }
            Ok(())
        }
        Command::Gels => commands::gels(),
        Command::Serve {
            scene,
            port,
            bind,
            allow_remote,
        } => {
            let addr: std::net::IpAddr = bind
                .parse()
                .with_context(|| format!("--bind: \"{bind}\" is not an IP address"))?;
            if !addr.is_loopback() && !allow_remote {
                bail!(
                    "--bind {addr} would expose the Lab beyond this computer; add --allow-remote if you mean it"
                );
            }
            let file = io::load_scene_file(scene.as_deref().unwrap_or("note-b"))?;
            commands::serve(file, addr, port)
        }
        Command::ExportLab { scene, out } => {
            let file = io::load_scene_file(scene.as_deref().unwrap_or("note-b"))?;
            commands::export_lab(file, &out)
        }
    }
}

mod commands;
