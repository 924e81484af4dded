//! `trellis view`: the replay page of a trace, written to a file or served
//! on localhost while the trace grows.

use crate::view::{data, page};
use anyhow::Context;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `trellis view`.
#[derive(clap::Args, Debug)]
pub struct ViewCmd {
    /// The trace (with --serve: the trace a run is writing; its `.partial`
    /// file is followed while it exists).
    pub trace: PathBuf,
    /// Where to write the page (default: the trace's name with .html).
    #[arg(short, long, value_name = "HTML")]
    pub output: Option<PathBuf>,
    /// Serve the page on localhost and follow the trace as it grows.
    #[arg(long)]
    pub serve: bool,
    /// The port for --serve.
    #[arg(long, default_value_t = 8047)]
    pub port: u16,
}

/// Runs the subcommand.
pub fn run(a: &ViewCmd) -> anyhow::Result<ExitCode> {
    if a.serve {
        return serve(a);
    }
    let f = std::fs::File::open(&a.trace).with_context(|| a.trace.display().to_string())?;
    let d = data::build(BufReader::new(f), &a.trace.display().to_string(), false)?;
    let out = a.output.clone().unwrap_or_else(|| a.trace.with_extension("html"));
    trellis_core::trace::create_parent(&out)?;
    std::fs::write(&out, page(&d)).with_context(|| out.display().to_string())?;
    println!(
        "{}: {} steps, {} cells, {} robots; open {} in a browser",
        d.name,
        d.steps.len(),
        d.cells.len(),
        d.robots.len(),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The trace as far as it is written: the `.partial` file of a run in
/// progress (up to its last complete line), else the trace itself.
fn current(trace: &Path) -> anyhow::Result<data::ViewData> {
    let mut partial = trace.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let (path, live) = if partial.exists() { (partial, true) } else { (trace.to_path_buf(), false) };
    let mut text = std::fs::read(&path).with_context(|| path.display().to_string())?;
    if live {
        let end = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        text.truncate(end);
    }
    let mut d = data::build(&text[..], &path.display().to_string(), live)?;
    d.live = true;
    Ok(d)
}

fn serve(a: &ViewCmd) -> anyhow::Result<ExitCode> {
    let addr = format!("127.0.0.1:{}", a.port);
    let server = tiny_http::Server::http(&addr).map_err(|e| anyhow::anyhow!("listening on {addr}: {e}"))?;
    println!("serving the viewer of {} on http://{addr}/ (Ctrl-C to stop)", a.trace.display());
    for req in server.incoming_requests() {
        let (body, kind) = match req.url() {
            "/" | "/index.html" => match current(&a.trace) {
                Ok(d) => (page(&d), "text/html; charset=utf-8"),
                Err(e) => {
                    (format!("<p>{e:#}</p><script>setTimeout(() => location.reload(), 1000)</script>"), "text/html")
                }
            },
            "/data.json" => match current(&a.trace) {
                Ok(d) => (serde_json::to_string(&d).expect("view data serialise"), "application/json"),
                Err(e) => (serde_json::json!({ "error": format!("{e:#}") }).to_string(), "application/json"),
            },
            _ => {
                let _ = req.respond(tiny_http::Response::from_string("not found").with_status_code(404));
                continue;
            }
        };
        let header = tiny_http::Header::from_bytes("Content-Type", kind).expect("a valid header");
        let _ = req.respond(tiny_http::Response::from_string(body).with_header(header));
    }
    Ok(ExitCode::SUCCESS)
}
