//! `scaena`: the command-line tool. Thin: parse arguments, read files, call
//! the library, write outputs atomically.

mod bench;
mod io;
mod progress;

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
    /// Render a scene: PNG, .npy, CSV, results JSON and an SVG figure.
    #[command(
        after_help = "Examples:\n  scaena render note-a\n  scaena render scenes/note_b.toml --size 200x100 --subsources 64 --out out/b\n  scaena render my.json --json > results.json"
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
        /// Treat warnings (a valid scene that is probably wrong) as errors:
        /// exit 2 and write nothing.
        #[arg(long)]
        deny_warnings: bool,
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
            deny_warnings,
        } => {
            let size = size.as_deref().map(parse_size).transpose()?;
            commands::render_cmd(&scene, &out, size, subsources, json, deny_warnings)
        }
        Command::Check {
            scene,
            deny_warnings,
        } => commands::check(&scene, deny_warnings),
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
    }
}

mod commands;
