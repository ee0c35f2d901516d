//! The `consph` command line (docs/design.md §5): parse, initialise MPI, set the
//! threads per rank, hand over to the driver.

use clap::{Args, Parser, Subcommand};
use consph::comm::Comm;
use consph::driver::{restart_plan, run, RestartArgs, RunOptions};
use consph::scene::{load_scene, resolve_plan};
use consph::Result;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "consph", version, about = "Consistent, large-neighbour SPH")]
struct Cli {
    /// Threads per rank (default: the cores of the node divided by the ranks
    /// on it; also CONSPH_THREADS).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene, or go on from a checkpoint (--restart DIR).
    Run {
        /// The scene file (TOML). With --restart: a scene to go on with,
        /// which must resolve to the checkpoint's parameters (default: the
        /// checkpoint's own scene).
        #[arg(required_unless_present = "restart")]
        scene: Option<PathBuf>,
        /// Override a key: --set section.key=value (a TOML value, or a
        /// plain string).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output folder (default output/<scene name>).
        #[arg(long, conflicts_with = "restart")]
        out: Option<PathBuf>,
        /// Go on from the checkpoint in this output folder (checkpoint/checkpoint.h5),
        /// writing into it.
        #[arg(long, value_name = "DIR")]
        restart: Option<PathBuf>,
        /// With --restart: go on even when the scene's parameters differ
        /// from the checkpoint's.
        #[arg(long, requires = "restart")]
        force: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Validate a scene; print the resolved parameters, pipeline and cost.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// The accuracy of the scene's correction (`sph.correction`) on its
    /// initial particles: interpolation errors of a linear, a quadratic and
    /// a sine function and their gradients, and σ(M0); one rank.
    Interpolate {
        #[command(flatten)]
        scene: SceneArgs,
        /// Append the rows to this CSV file (written with a header when new).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write a scene's initial conditions only.
    Ic {
        #[command(flatten)]
        scene: SceneArgs,
        /// The HDF5 file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Time the hot loops.
    Bench(consph::bench::BenchArgs),
}

#[derive(Args)]
struct SceneArgs {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Override a key: --set section.key=value (a TOML value, or a plain
    /// string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

fn threads_per_rank(cli: Option<usize>, comm: &Comm) -> Result<usize> {
    if let Some(t) = cli {
        return if t >= 1 {
            Ok(t)
        } else {
            Err("--threads must be ≥ 1".into())
        };
    }
    if let Ok(s) = std::env::var("CONSPH_THREADS") {
        return match s.trim().parse::<usize>() {
            Ok(t) if t >= 1 => Ok(t),
            _ => Err(format!("CONSPH_THREADS = {s:?}: expected a whole number ≥ 1").into()),
        };
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    Ok((cores / comm.ranks_on_node().max(1)).max(1))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let comm = Comm::init();
    let result = execute(cli, &comm);
    let code = match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            if comm.is_root() {
                eprintln!("error: {msg}");
            }
            ExitCode::FAILURE
        }
    };
    drop(comm);
    code
}

fn execute(cli: Cli, comm: &Comm) -> Result<()> {
    let threads = threads_per_rank(cli.threads, comm)?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))?;
    match cli.command {
        Command::Run {
            scene,
            sets,
            out,
            restart,
            force,
            quiet,
        } => {
            let (plan, resume, out_dir) = match &restart {
                Some(dir) => {
                    let args = RestartArgs {
                        scene: scene.as_deref(),
                        sets: &sets,
                        force,
                    };
                    let (plan, cp) = restart_plan(comm, dir, &args)?;
                    (plan, Some(cp), dir.clone())
                }
                None => {
                    let scene = scene.expect("clap requires a scene without --restart");
                    let plan = resolve_plan(load_scene(&scene, &sets)?)?;
                    let out_dir = out.unwrap_or_else(|| PathBuf::from("output").join(&plan.name));
                    (plan, None, out_dir)
                }
            };
            if comm.is_root() && !quiet {
                eprint!(
                    "{}",
                    plan.summary(comm.size(), threads, &consph::driver::pipeline(&plan))
                );
            }
            let opts = RunOptions {
                out_dir,
                verbose: !quiet && comm.is_root(),
            };
            consph::signals::catch_stop_signals();
            let summary = run(&plan, comm, &opts, resume)?;
            if opts.verbose {
                eprint!("{}", summary.report());
            }
            Ok(())
        }
        Command::Check { scene } => {
            let plan = resolve_plan(load_scene(&scene.scene, &scene.sets)?)?;
            if comm.is_root() {
                print!(
                    "{}",
                    plan.describe(comm.size(), threads, &consph::driver::pipeline(&plan))
                );
            }
            Ok(())
        }
        Command::Interpolate { scene, out } => {
            let plan = resolve_plan(load_scene(&scene.scene, &scene.sets)?)?;
            let report = consph::study::interpolate(&plan, comm)?;
            let rows = consph::study::interpolation_csv(&plan, &report);
            print!("{}", rows.join("\n") + "\n");
            if let Some(path) = out {
                consph::study::append_interpolation_csv(&path, &rows)?;
            }
            Ok(())
        }
        Command::Ic { scene, out } => {
            let plan = resolve_plan(load_scene(&scene.scene, &scene.sets)?)?;
            Ok(consph::driver::write_initial_conditions(&plan, comm, &out)?)
        }
        Command::Bench(args) => Ok(consph::bench::run(&args, threads)?),
    }
}
