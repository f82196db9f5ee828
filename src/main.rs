//! The `roadlux` command: `serve` (the default), `worker`, `evaluate`, `export-radiance`, `report`,
//! `picture`, `photometry`,
//! `healthcheck`, `openapi`.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use roadlux::config::{DEFAULT_ADDR, ServeConfig};

/// mimalloc instead of the C library's allocator: the static musl build (the Docker image)
/// with musl's malloc ran an optimisation 3.7× slower than the glibc build, its threads
/// waiting on the allocator; with mimalloc both builds run at the same speed.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "roadlux",
    version,
    about = "Road-lighting calculations (EN 13201 / CIE 140) as a service and a CLI"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Options for `serve` also work without the subcommand name.
    #[command(flatten)]
    serve: ServeConfig,
}

#[derive(Subcommand)]
enum Command {
    /// Run the HTTP service (the default when no command is given).
    Serve(ServeConfig),
    /// Claim and run work units of the shared job queue (ROADLUX_DATABASE_URL); no HTTP.
    Worker(roadlux::api::worker::WorkerCommand),
    /// Evaluate a scheme JSON file (same shape as POST /v1/evaluate) and print the result JSON.
    Evaluate {
        /// Scheme JSON file (`-` for standard input).
        scheme: String,
        #[command(flatten)]
        limits: roadlux::config::Limits,
    },
    /// Optimise: an optimisation request JSON file (same shape as POST /v1/jobs/optimise),
    /// run here on all cores; prints the result JSON (top-K, Pareto front, each re-verified).
    Optimise {
        /// Optimisation request JSON file (`-` for standard input).
        request: String,
        #[command(flatten)]
        limits: roadlux::config::Limits,
    },
    /// Fit a carriageway's r-table to calibrated HDR pictures or spot readings: a request JSON
    /// file (same shape as POST /v1/surfaces/fit) plus picture files; prints the fit report.
    FitSurface {
        /// Fit request JSON file (`-` for standard input).
        request: String,
        /// A Radiance picture to add (its view from its VIEW= line); repeatable.
        #[arg(long = "image")]
        images: Vec<String>,
        /// Write the fitted table as our CSV here.
        #[arg(long)]
        csv: Option<String>,
        /// Write the fitted table as a Radiance data file here (3-D with several α planes).
        #[arg(long)]
        radiance: Option<String>,
        #[command(flatten)]
        limits: roadlux::config::Limits,
    },
    /// Export a scheme JSON file (same shape as POST /v1/evaluate) as a Radiance scene in DIR;
    /// `sh DIR/run.sh` then computes the engine's grids with rtrace. Prints the file list as JSON.
    ExportRadiance {
        /// Scheme JSON file (`-` for standard input).
        scheme: String,
        /// Directory to write the scene into (created if needed).
        dir: String,
        #[command(flatten)]
        limits: roadlux::config::Limits,
    },
    /// Write the report of a scheme JSON file (same as POST /v1/report) as PDF or HTML.
    Report {
        /// Scheme JSON file (`-` for standard input).
        scheme: String,
        /// Output file: `.pdf` or `.html`.
        #[arg(short = 'o', long = "output")]
        output: String,
        #[command(flatten)]
        limits: roadlux::config::Limits,
    },
    /// Draw one picture of a scheme JSON file: a plan (`.svg`, `.png`), its grid (`.csv`), or
    /// the observer's view (`--quantity view`, `.png` or `.hdr`), as /v1/pictures does.
    Picture {
        /// Scheme JSON file (`-` for standard input).
        scheme: String,
        /// Strip id.
        #[arg(long)]
        area: String,
        /// luminance, eh, ehs, esc_pos_x, esc_neg_x, ev_pos_x, ev_neg_x, or view.
        #[arg(long)]
        quantity: Option<String>,
        /// Observer index (default: lowest Uo).
        #[arg(long)]
        observer: Option<String>,
        /// viridis or classic.
        #[arg(long)]
        colormap: Option<String>,
        /// Observer view width and height, pixels; horizontal field of view, degrees.
        #[arg(long)]
        width: Option<String>,
        #[arg(long)]
        height: Option<String>,
        #[arg(long)]
        fov_deg: Option<String>,
        /// Output file: `.svg`, `.png`, `.csv` or `.hdr`.
        #[arg(short = 'o', long = "output")]
        output: String,
        #[command(flatten)]
        limits: roadlux::config::Limits,
    },
    /// Parse an IES or LDT file and print its summary and validation report as JSON.
    Photometry {
        /// IES LM-63 or EULUMDAT file.
        file: String,
    },
    /// Exit 0 if the service at ADDR answers GET /healthz with 200 (for container health checks).
    Healthcheck {
        #[arg(long, env = "ROADLUX_ADDR", default_value = DEFAULT_ADDR)]
        addr: SocketAddr,
    },
    /// Print the OpenAPI document (the committed openapi/openapi.json is this output).
    Openapi,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        None => serve(cli.serve),
        Some(Command::Serve(c)) => serve(c),
        Some(Command::Worker(c)) => worker(c),
        Some(Command::Evaluate { scheme, limits }) => {
            print_result(roadlux::api::cli::evaluate(&scheme, &limits))
        }
        Some(Command::Optimise { request, limits }) => {
            print_result(roadlux::api::cli::optimise(&request, &limits))
        }
        Some(Command::FitSurface {
            request,
            images,
            csv,
            radiance,
            limits,
        }) => print_result(roadlux::api::cli::fit_surface(
            &request,
            &images,
            csv.as_deref(),
            radiance.as_deref(),
            &limits,
        )),
        Some(Command::ExportRadiance {
            scheme,
            dir,
            limits,
        }) => print_result(roadlux::api::cli::export_radiance(&scheme, &dir, &limits)),
        Some(Command::Report {
            scheme,
            output,
            limits,
        }) => print_result(roadlux::api::cli::report(&scheme, &output, &limits)),
        Some(Command::Picture {
            scheme,
            area,
            quantity,
            observer,
            colormap,
            width,
            height,
            fov_deg,
            output,
            limits,
        }) => {
            let args = roadlux::api::cli::PictureArgs {
                area: &area,
                quantity: quantity.as_deref(),
                observer: observer.as_deref(),
                colormap: colormap.as_deref(),
                width: width.as_deref(),
                height: height.as_deref(),
                fov_deg: fov_deg.as_deref(),
            };
            print_result(roadlux::api::cli::picture(&scheme, &output, &args, &limits))
        }
        Some(Command::Photometry { file }) => print_result(roadlux::api::cli::photometry(&file)),
        Some(Command::Healthcheck { addr }) => healthcheck(addr),
        Some(Command::Openapi) => match roadlux::api::openapi().to_pretty_json() {
            Ok(s) => print_out(&s),
            Err(e) => {
                eprintln!("roadlux: {e}");
                ExitCode::FAILURE
            }
        },
    }
}

fn serve(config: ServeConfig) -> ExitCode {
    let format = config.log_format;
    on_runtime(format, roadlux::startup::run(config))
}

fn worker(cmd: roadlux::api::worker::WorkerCommand) -> ExitCode {
    let format = cmd.log_format;
    on_runtime(format, roadlux::startup::run_worker(cmd))
}

/// Logging in `format`, then `task` on a multi-threaded tokio runtime; a failure to start the
/// runtime or the task's error is logged as fatal (exit 1).
fn on_runtime(
    format: roadlux::config::LogFormat,
    task: impl std::future::Future<Output = Result<(), String>>,
) -> ExitCode {
    roadlux::telemetry::init(format);
    let mut builder = tokio::runtime::Builder::new_multi_thread();
    builder.enable_all().thread_name("roadlux-io");
    // tokio's own variable, when set, chooses the number of I/O threads as documented.
    if std::env::var_os("TOKIO_WORKER_THREADS").is_none() {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        builder.worker_threads(io_threads(cores));
    }
    let rt = match builder.build() {
        Ok(rt) => rt,
        Err(e) => {
            roadlux::telemetry::fatal(format, &format!("cannot start the runtime: {e}"));
            return ExitCode::FAILURE;
        }
    };
    match rt.block_on(task) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            roadlux::telemetry::fatal(format, &e);
            ExitCode::FAILURE
        }
    }
}

/// I/O threads of the runtime for `cores` cores: a third of them, at least one. The
/// calculations run on their own pools (one thread per core); the I/O threads read and parse
/// requests and write answers, about a third of a request's CPU. One I/O thread instead of
/// two on 2 cores: 4 974–6 143 evaluations/s instead of 3 506–5 579, p99 8.2–12.9 ms instead
/// of 10.2–16.6, A/B on a shared host (docs/PERFORMANCE.md, "HTTP throughput").
fn io_threads(cores: usize) -> usize {
    cores.div_ceil(3).max(1)
}

/// Writes `s` and a newline on stdout. A reader that stops early (`roadlux photometry F | head`)
/// closes the pipe: that ends the output quietly (exit 0, as other Unix tools do), it is not
/// a panic; any other write error is reported (exit 1).
fn print_out(s: &str) -> ExitCode {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{s}").and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("roadlux: cannot write the output: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Prints `Ok` JSON on stdout (exit 0), or the problem on stderr (exit 1 for bad input).
fn print_result(r: Result<String, String>) -> ExitCode {
    match r {
        Ok(s) => print_out(&s),
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

/// A minimal HTTP/1.1 client: the runtime image has no shell and no curl.
fn healthcheck(mut addr: SocketAddr) -> ExitCode {
    if addr.ip().is_unspecified() {
        addr.set_ip(if addr.is_ipv4() {
            std::net::Ipv4Addr::LOCALHOST.into()
        } else {
            std::net::Ipv6Addr::LOCALHOST.into()
        });
    }
    let check = || -> std::io::Result<bool> {
        let t = Duration::from_secs(3);
        let mut s = TcpStream::connect_timeout(&addr, t)?;
        s.set_read_timeout(Some(t))?;
        s.set_write_timeout(Some(t))?;
        write!(
            s,
            "GET /healthz HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
        )?;
        let mut buf = Vec::new();
        s.read_to_end(&mut buf)?;
        Ok(buf.starts_with(b"HTTP/1.1 200"))
    };
    match check() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("roadlux healthcheck: {addr} answered, but not 200");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("roadlux healthcheck: {addr}: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::io_threads;

    #[test]
    fn a_third_of_the_cores_do_the_io() {
        assert_eq!(io_threads(1), 1);
        assert_eq!(io_threads(2), 1);
        assert_eq!(io_threads(3), 1);
        assert_eq!(io_threads(4), 2);
        assert_eq!(io_threads(8), 3);
        assert_eq!(io_threads(16), 6);
    }
}
