//! `fair batch INPUTS… -o DIR [--jobs N] [--report FILE] [--resume] [--shard I/N]
//! [-- FAIR OPTIONS…]`: fair (or fill, with `-- --fill-holes`) many meshes in one command.
//!
//! Inputs are mesh files, folders (every mesh file directly in them), glob patterns, and
//! `--manifest FILE` (one path per line, or JSON lines `{"input": PATH, "output": NAME,
//! OPTION: VALUE…}` with per-item options named as the long options). Each output goes to
//! DIR under the input's file name, written atomically. One JSON line per mesh is streamed
//! to stdout (or `--report FILE`); a failure on one mesh never stops the others, and the
//! exit code is 1 when any failed. `--resume` skips meshes whose output exists. `--shard
//! I/N` (0 ≤ I < N) takes every N-th mesh from the I-th on; without it a Slurm array task
//! takes I = SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN and N = SLURM_ARRAY_TASK_COUNT.

use super::common::{check_output, load_document, save};
use super::fill::fill_step;
use super::flow::FairArgs;
use clap::{Args, Parser};
use fair::flow::StopReason;
use fair::pipeline::fair_mesh;
use fair::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{json, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Arguments of `fair batch`.
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// Mesh files, folders (every mesh file directly in them) or glob patterns (quoted:
    /// 'scans/**/*.ply').
    #[arg(value_name = "INPUT")]
    pub inputs: Vec<String>,
    /// A manifest: one mesh path per line, or JSON lines {"input": PATH, "output": NAME,
    /// OPTION: VALUE…} with options of `fair IN -o OUT` for that mesh (paths relative to the
    /// manifest's folder; NAME a bare file name inside the output folder; # comments).
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    /// Output folder (created if missing); each output has its input's file name.
    #[arg(short, long, value_name = "DIR", required = true)]
    pub output: Option<PathBuf>,
    /// Meshes processed at once (each also uses the machine's cores for its own work).
    #[arg(short, long, value_name = "N", default_value_t = 1)]
    pub jobs: usize,
    /// Stream the JSON lines into FILE instead of stdout (appended to with --resume).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Skip meshes whose output already exists (outputs are written atomically, so an
    /// existing one is complete); their line says "skipped".
    #[arg(long)]
    pub resume: bool,
    /// Process only shard I of N (0 ≤ I < N): the meshes at positions I, I + N, I + 2N, …
    /// of the sorted input list. Default: from a Slurm job array (SLURM_ARRAY_TASK_ID −
    /// SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT), else everything.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    /// Options of `fair IN -o OUT` for every mesh, after `--` (e.g. `-- --fill-holes`).
    #[arg(last = true, value_name = "FAIR OPTIONS")]
    pub fair_options: Vec<String>,
}

/// One mesh to process.
#[derive(Clone, Debug, PartialEq)]
struct Item {
    input: PathBuf,
    output: PathBuf,
    /// Per-item options (from a JSON manifest line), as command-line words.
    options: Vec<String>,
}

/// The options of one mesh, parsed as `fair IN -o OUT OPTIONS…` (a later value of an option
/// replaces an earlier one, so an item's options override the batch's).
#[derive(Parser, Debug)]
#[command(name = "fair", args_override_self = true)]
struct ItemCli {
    #[command(flatten)]
    fair: FairArgs,
}

/// Options that write something besides the output mesh, or print, per run: not per item.
const NOT_IN_BATCH: [&str; 5] = [
    "--log",
    "--plot",
    "--snapshot",
    "--json",
    "--save-on-interrupt",
];

/// Run `fair batch`.
pub fn run(args: &BatchArgs) -> Result<()> {
    let Some(out_dir) = args.output.as_deref() else {
        return Err(Error::BadInput("usage: fair batch INPUT… -o DIR".into()));
    };
    if args.jobs == 0 {
        return Err(Error::BadInput("--jobs must be at least 1".into()));
    }
    let (shard, count) = shard(args.shard.as_deref())?;
    let all = collect_items(args, out_dir)?;
    check_common_options(out_dir, &args.fair_options)?;
    let items: Vec<Item> = all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % count == shard)
        .map(|(_, item)| item)
        .collect();
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::Output(format!("{}: cannot create: {e}", out_dir.display())))?;
    let sink = Sink::open(args.report.as_deref(), args.resume)?;
    let bar = progress_bar(items.len(), args.quiet);
    let failed = AtomicUsize::new(0);
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..args.jobs.min(items.len().max(1)) {
            scope.spawn(|| {
                while let Some(item) = items.get(next.fetch_add(1, Ordering::SeqCst)) {
                    let line = process(item, args, (shard, count));
                    if line["status"] == "failed" {
                        failed.fetch_add(1, Ordering::SeqCst);
                    }
                    sink.line(&line);
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    sink.finish()?;
    let failed = failed.into_inner();
    if failed > 0 {
        return Err(Error::Compute(format!(
            "{failed} of {} mesh(es) failed (see their report lines)",
            items.len()
        )));
    }
    Ok(())
}

/// The shard `(i, n)` from `--shard I/N`, else from a Slurm job array, else `(0, 1)`.
fn shard(given: Option<&str>) -> Result<(usize, usize)> {
    if let Some(text) = given {
        return parse_shard(text, "--shard");
    }
    let var = |name: &str| std::env::var(name).ok().filter(|v| !v.trim().is_empty());
    match (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT")) {
        (Some(id), Some(count)) => {
            let number = |v: &str, name: &str| {
                v.trim().parse::<usize>().map_err(|_| {
                    Error::BadInput(format!("{name}={v} is not a non-negative integer"))
                })
            };
            let id = number(&id, "SLURM_ARRAY_TASK_ID")?;
            let min = match var("SLURM_ARRAY_TASK_MIN") {
                Some(m) => number(&m, "SLURM_ARRAY_TASK_MIN")?,
                None => 0,
            };
            let index = id.checked_sub(min).ok_or_else(|| {
                Error::BadInput(format!(
                    "SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"
                ))
            })?;
            parse_shard(&format!("{index}/{count}"), "the Slurm array task")
        }
        _ => Ok((0, 1)),
    }
}

fn parse_shard(text: &str, what: &str) -> Result<(usize, usize)> {
    let parsed = text.split_once('/').and_then(|(i, n)| {
        Some((
            i.trim().parse::<usize>().ok()?,
            n.trim().parse::<usize>().ok()?,
        ))
    });
    match parsed {
        Some((i, n)) if n > 0 && i < n => Ok((i, n)),
        _ => Err(Error::BadInput(format!(
            "{what}: shard '{text}' is not I/N with 0 <= I < N"
        ))),
    }
}

/// Every input, sorted by path, each once, with its output in `out_dir`; two inputs with
/// one output name are refused.
fn collect_items(args: &BatchArgs, out_dir: &Path) -> Result<Vec<Item>> {
    let mut items = Vec::new();
    for input in &args.inputs {
        for path in expand(input)? {
            items.push(item_for(path, None, Vec::new(), out_dir));
        }
    }
    if let Some(manifest) = &args.manifest {
        items.extend(read_manifest(manifest, out_dir)?);
    }
    items.sort_by(|a, b| a.input.cmp(&b.input));
    items.dedup_by(|a, b| a.input == b.input && a.output == b.output);
    if items.is_empty() {
        return Err(Error::BadInput(
            "fair batch: no input meshes (give files, folders, globs or --manifest)".into(),
        ));
    }
    let mut outputs: Vec<(&Path, &Path)> = items
        .iter()
        .map(|i| (i.output.as_path(), i.input.as_path()))
        .collect();
    outputs.sort();
    if let Some(w) = outputs.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(Error::BadInput(format!(
            "{} and {} would both be written to {}",
            w[0].1.display(),
            w[1].1.display(),
            w[0].0.display()
        )));
    }
    Ok(items)
}

/// Whether `name` is a bare file name (one normal path component: no folder, no `..`, not
/// absolute), so that a manifest's output stays inside the output folder.
fn is_file_name(name: &str) -> bool {
    let mut components = Path::new(name).components();
    matches!(components.next(), Some(std::path::Component::Normal(_)))
        && components.next().is_none()
}

fn item_for(input: PathBuf, name: Option<&str>, options: Vec<String>, out_dir: &Path) -> Item {
    let name = name
        .map(PathBuf::from)
        .or_else(|| input.file_name().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("out.obj"));
    Item {
        output: out_dir.join(name),
        input,
        options,
    }
}

/// True when `path` has a mesh file's extension.
fn is_mesh(path: &Path) -> bool {
    path.is_file() && fair::io::Format::from_path(path).is_ok()
}

/// A file as itself, a folder as the mesh files directly in it, anything else as a glob
/// pattern (which must match something).
fn expand(input: &str) -> Result<Vec<PathBuf>> {
    let path = Path::new(input);
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    if path.is_dir() {
        let entries = std::fs::read_dir(path)
            .map_err(|e| Error::input(path, format!("cannot list the folder: {e}")))?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| is_mesh(p))
            .collect();
        files.sort();
        return Ok(files);
    }
    let paths = glob::glob(input).map_err(|e| {
        Error::BadInput(format!("{input}: not a file, folder or glob pattern: {e}"))
    })?;
    let files: Vec<PathBuf> = paths
        .filter_map(|p| p.ok())
        .filter(|p| is_mesh(p))
        .collect();
    if files.is_empty() {
        return Err(Error::BadInput(format!(
            "{input}: no such file or folder, and no mesh file matches it as a glob pattern"
        )));
    }
    Ok(files)
}

/// The items of a manifest: a path per line, or a JSON object per line.
fn read_manifest(manifest: &Path, out_dir: &Path) -> Result<Vec<Item>> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| Error::input(manifest, format!("cannot read the manifest: {e}")))?;
    let base = manifest.parent().unwrap_or(Path::new("."));
    let mut items = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = |msg: String| Error::input(manifest, format!("line {}: {msg}", k + 1));
        if !line.starts_with('{') {
            items.push(item_for(base.join(line), None, Vec::new(), out_dir));
            continue;
        }
        let value: Value = serde_json::from_str(line).map_err(|e| at(format!("{e}")))?;
        let Value::Object(map) = value else {
            return Err(at("not a JSON object".into()));
        };
        let input = map
            .get("input")
            .and_then(Value::as_str)
            .ok_or_else(|| at("no \"input\" path".into()))?;
        let name = match map.get("output") {
            None => None,
            Some(Value::String(s)) if is_file_name(s) => Some(s.as_str()),
            Some(Value::String(s)) => {
                return Err(at(format!(
                    "\"output\" must be a file name inside -o DIR, not {s:?}"
                )))
            }
            Some(_) => return Err(at("\"output\" must be a file name".into())),
        };
        let mut options = Vec::new();
        for (key, value) in map.iter().filter(|(k, _)| *k != "input" && *k != "output") {
            options.extend(option_words(key, value).map_err(at)?);
        }
        items.push(item_for(base.join(input), name, options, out_dir));
    }
    Ok(items)
}

/// `"smoothing_length": 2` as `--smoothing-length 2`, `"fill_holes": true` as
/// `--fill-holes` (false: nothing).
fn option_words(key: &str, value: &Value) -> std::result::Result<Vec<String>, String> {
    let flag = format!("--{}", key.replace('_', "-"));
    match value {
        Value::Bool(true) => Ok(vec![flag]),
        Value::Bool(false) | Value::Null => Ok(Vec::new()),
        Value::Number(n) => Ok(vec![flag, n.to_string()]),
        Value::String(s) => Ok(vec![flag, s.clone()]),
        _ => Err(format!("option \"{key}\": a number, a string or a boolean")),
    }
}

/// The batch's own `-- OPTIONS` fail before any work when they are bad for every mesh.
fn check_common_options(out_dir: &Path, common: &[String]) -> Result<()> {
    let probe = Item {
        input: PathBuf::from("batch.obj"),
        output: out_dir.join("batch.obj"),
        options: Vec::new(),
    };
    let args = item_args(&probe, common)?;
    if args.fill.fill_holes {
        args.refuse_fairing_only()
    } else {
        args.settings().map(|_| ())
    }
}

/// The arguments of one item: the batch's options, then the item's.
fn item_args(item: &Item, common: &[String]) -> Result<FairArgs> {
    let mut words = vec![
        "fair".to_string(),
        item.input.display().to_string(),
        "-o".to_string(),
        item.output.display().to_string(),
    ];
    words.extend(common.iter().cloned());
    words.extend(item.options.iter().cloned());
    if let Some(w) = words.iter().find(|w| NOT_IN_BATCH.contains(&w.as_str())) {
        return Err(Error::BadInput(format!(
            "{w} is not available in fair batch (one report line per mesh is written)"
        )));
    }
    ItemCli::try_parse_from(&words)
        .map(|c| c.fair)
        .map_err(|e| {
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("bad options")
                .trim_start_matches("error: ");
            Error::BadInput(format!("options {}: {first}", words[4..].join(" ")))
        })
}

/// Process one item into its report line (never fails: a failure is the line's `error`).
fn process(item: &Item, args: &BatchArgs, (shard, count): (usize, usize)) -> Value {
    let start = Instant::now();
    let outcome = if args.resume && item.output.exists() {
        Ok(None)
    } else {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_item(item, &args.fair_options, start).map(Some)
        }))
        .unwrap_or_else(|_| Err(Error::Compute("internal error (panic)".into())))
    };
    let (status, report, error) = match outcome {
        Ok(Some(report)) => ("ok", report, Value::Null),
        Ok(None) => ("skipped", Value::Null, Value::Null),
        Err(e) => (
            "failed",
            Value::Null,
            json!({ "message": with_input(&item.input, &e), "exit_code": e.exit_code() }),
        ),
    };
    json!({
        "input": item.input.display().to_string(),
        "output": item.output.display().to_string(),
        "status": status,
        "seconds": start.elapsed().as_secs_f64(),
        "shard": [shard, count],
        "report": report,
        "error": error,
    })
}

/// The message of `error` on `input`, beginning with the input's path as the readers'
/// messages do (the pipeline's, such as an orientation refusal, do not name the file).
fn with_input(input: &Path, error: &Error) -> String {
    let message = error.to_string();
    let path = input.display().to_string();
    if message.starts_with(&path) {
        message
    } else {
        format!("{path}: {message}")
    }
}

/// Read, fair or fill, write; the command's `--json` object.
fn run_item(item: &Item, common: &[String], start: Instant) -> Result<Value> {
    let args = item_args(item, common)?;
    check_output(&item.input, &item.output, args.overwrite)?;
    let time_limit = match args.time_limit {
        Some(t) if t.is_finite() && t > 0.0 => std::time::Duration::try_from_secs_f64(t).ok(),
        Some(t) => {
            return Err(Error::BadInput(format!(
                "--time-limit must be a positive number of seconds (got {t})"
            )))
        }
        None => None,
    };
    if args.fill.fill_holes {
        args.refuse_fairing_only()?;
        let document = load_document(&item.input, true)?;
        let mut mesh = document.mesh.clone();
        let mut options = args.fill.options();
        options.time_limit = time_limit.map(|l| l.saturating_sub(start.elapsed()));
        let report = fill_step(&mut mesh, &options, true)?;
        save(&document, &item.output, &mesh, true)?;
        return Ok(report.to_json());
    }
    let mut settings = args.settings()?;
    settings.time_limit = time_limit;
    let document = load_document(&item.input, true)?;
    args.read_vertex_lists(&mut settings, document.mesh.num_vertices())?;
    let (done, report) = fair_mesh(document.mesh.clone(), &settings, None, Some(start))?;
    if done.report.stop_reason == StopReason::Interrupted {
        return Err(Error::Interrupted("interrupted; nothing written".into()));
    }
    save(&document, &item.output, &done.mesh, true)?;
    Ok(report)
}

/// Where the report lines go: stdout or a file, one line at a time, as they come.
struct Sink {
    out: Mutex<Box<dyn Write + Send>>,
    error: Mutex<Option<String>>,
}

impl Sink {
    fn open(report: Option<&Path>, append: bool) -> Result<Sink> {
        let out: Box<dyn Write + Send> = match report {
            None => Box::new(std::io::stdout()),
            Some(path) => Box::new(
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(append)
                    .write(true)
                    .truncate(!append)
                    .open(path)
                    .map_err(|e| Error::Output(format!("{}: cannot open: {e}", path.display())))?,
            ),
        };
        Ok(Sink {
            out: Mutex::new(out),
            error: Mutex::new(None),
        })
    }

    /// Write one line and flush it (the first write error is kept for [`Sink::finish`]).
    fn line(&self, value: &Value) {
        let mut out = self.out.lock().unwrap_or_else(|e| e.into_inner());
        if let Err(e) = writeln!(out, "{value}").and_then(|_| out.flush()) {
            let mut error = self.error.lock().unwrap_or_else(|e| e.into_inner());
            error.get_or_insert_with(|| format!("cannot write a report line: {e}"));
        }
    }

    fn finish(self) -> Result<()> {
        match self.error.into_inner().unwrap_or_else(|e| e.into_inner()) {
            Some(e) => Err(Error::Output(e)),
            None => Ok(()),
        }
    }
}

fn progress_bar(len: usize, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "fair batch: {bar:30} {pos}/{len} meshes  [{elapsed} < {eta}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse_bad_forms() {
        assert_eq!(parse_shard("2/5", "--shard").unwrap(), (2, 5));
        for bad in ["5/5", "1", "a/b", "0/0", "-1/3"] {
            assert!(parse_shard(bad, "--shard").is_err(), "{bad}");
        }
    }

    #[test]
    fn json_options_become_words() {
        let words = option_words("smoothing_length", &json!(2.5)).unwrap();
        assert_eq!(words, ["--smoothing-length", "2.5"]);
        assert_eq!(
            option_words("fill_holes", &json!(true)).unwrap(),
            ["--fill-holes"]
        );
        assert!(option_words("converge", &json!(false)).unwrap().is_empty());
        assert!(option_words("fix", &json!([1, 2])).is_err());
    }
}
