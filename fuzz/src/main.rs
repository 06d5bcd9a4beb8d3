//! A stable-toolchain fuzzing loop for ambidex's scenario parser and URDF loader: seeded
//! mutations of a committed corpus, each input run under `catch_unwind`; a panicking input is
//! written to `fuzz/crashes/`. See README.md.
//!
//! ```text
//! ambidex-fuzz [--target scenario|urdf|all] [--seconds N] [--seed S]
//! ambidex-fuzz --replay FILE...
//! ```

use std::collections::{BTreeMap, BTreeSet};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use ambidex_fuzz::{mutate, Rng, Target};

/// The message and place of the last panic, recorded by the hook instead of printed.
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Inputs are cut to this length (bytes).
const MAX_LEN: usize = 64 * 1024;

/// Mutants kept for further mutation (those with an outcome not seen before).
const POOL_LIMIT: usize = 2048;

/// An input slower than this is reported and saved.
const SLOW: Duration = Duration::from_secs(2);

struct Options {
    targets: Vec<Target>,
    seconds: f64,
    seed: u64,
    replay: Vec<PathBuf>,
}

fn usage() -> String {
    "usage: ambidex-fuzz [--target scenario|urdf|all] [--seconds N] [--seed S]\n       \
     ambidex-fuzz --replay FILE..."
        .to_string()
}

fn parse_args() -> Result<Options, String> {
    let mut o = Options {
        targets: vec![Target::Scenario, Target::Urdf],
        seconds: 60.0,
        seed: 1,
        replay: Vec::new(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let (key, inline) = match a.split_once('=') {
            Some((k, v)) => (k.to_string(), Some(v.to_string())),
            None => (a.clone(), None),
        };
        let mut value = || inline.clone().or_else(|| args.next()).ok_or_else(usage);
        match key.as_str() {
            "--target" => {
                o.targets = match value()?.as_str() {
                    "scenario" => vec![Target::Scenario],
                    "urdf" => vec![Target::Urdf],
                    "all" => vec![Target::Scenario, Target::Urdf],
                    other => return Err(format!("unknown target '{other}'\n{}", usage())),
                }
            }
            "--seconds" => {
                o.seconds = value()?
                    .parse()
                    .map_err(|_| format!("--seconds: not a number\n{}", usage()))?
            }
            "--seed" => {
                o.seed = value()?
                    .parse()
                    .map_err(|_| format!("--seed: not an integer\n{}", usage()))?
            }
            "--replay" => {
                o.replay.extend(inline.map(PathBuf::from));
                o.replay.extend(args.by_ref().map(PathBuf::from));
            }
            "-h" | "--help" => return Err(usage()),
            other => return Err(format!("unknown option '{other}'\n{}", usage())),
        }
    }
    Ok(o)
}

fn fuzz_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Where relative paths in scenario inputs (a `robot.urdf`) resolve: the URDF corpus.
fn scenario_base_dir() -> PathBuf {
    fuzz_dir().join("corpus/urdf")
}

fn load_corpus(target: Target) -> Result<Vec<Vec<u8>>, String> {
    let dir = fuzz_dir().join("corpus").join(target.name());
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == target.extension()))
        .collect();
    files.sort();
    let corpus: Vec<Vec<u8>> = files.iter().filter_map(|p| std::fs::read(p).ok()).collect();
    if corpus.is_empty() {
        return Err(format!(
            "{}: no *.{} inputs",
            dir.display(),
            target.extension()
        ));
    }
    Ok(corpus)
}

/// Runs one input; `Err` holds the panic message.
fn run_one(target: Target, data: &[u8], base_dir: &Path) -> Result<String, String> {
    panic::catch_unwind(AssertUnwindSafe(|| target.run(data, base_dir))).map_err(|_| {
        LAST_PANIC
            .lock()
            .ok()
            .and_then(|mut p| p.take())
            .unwrap_or_else(|| "a panic without a message".to_string())
    })
}

/// FNV-1a, to name a crash file after its content.
fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn save(target: Target, kind: &str, data: &[u8]) -> PathBuf {
    let dir = fuzz_dir().join("crashes");
    let path = dir.join(format!(
        "{}-{kind}-{:016x}.{}",
        target.name(),
        fnv(data),
        target.extension()
    ));
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, data)) {
        eprintln!("cannot write {}: {e}", path.display());
    }
    path
}

#[derive(Default)]
struct Report {
    execs: u64,
    /// Inputs that loaded and went through every stage of the target.
    accepted: u64,
    crashes: BTreeMap<String, PathBuf>,
    slow: u64,
    slowest: Duration,
}

fn fuzz(target: Target, seconds: f64, seed: u64) -> Result<Report, String> {
    let corpus = load_corpus(target)?;
    let base_dir = scenario_base_dir();
    let mut rng = Rng::new(seed ^ fnv(target.name().as_bytes()));
    let mut pool: Vec<Vec<u8>> = corpus.clone();
    let mut outcomes: BTreeSet<String> = BTreeSet::new();
    let mut report = Report::default();
    let start = Instant::now();
    let budget = Duration::from_secs_f64(seconds.max(0.0));
    let mut next_status = Duration::from_secs(10);

    // The corpus itself first: it must not crash, and its outcomes are the known ones.
    for input in &corpus {
        if let Ok(o) = run_one(target, input, &base_dir) {
            outcomes.insert(o);
        }
    }
    while start.elapsed() < budget {
        let Some(parent) = rng.pick(&pool) else {
            break;
        };
        let mut input = mutate(parent, &corpus, target.dictionary(), &mut rng);
        input.truncate(MAX_LEN);
        let t0 = Instant::now();
        let outcome = run_one(target, &input, &base_dir);
        let took = t0.elapsed();
        report.execs += 1;
        report.slowest = report.slowest.max(took);
        if took > SLOW {
            report.slow += 1;
            let path = save(target, "slow", &input);
            eprintln!(
                "[{}] slow input ({took:.1?}): {}",
                target.name(),
                path.display()
            );
        }
        match outcome {
            Ok(o) => {
                report.accepted += u64::from(o.starts_with("ok"));
                if outcomes.insert(o) {
                    if pool.len() >= POOL_LIMIT {
                        let i = corpus.len() + rng.below(pool.len() - corpus.len());
                        pool[i] = input;
                    } else {
                        pool.push(input);
                    }
                }
            }
            Err(message) => {
                // One saved input per panic site (the message's first line holds the place).
                let site = message.lines().next().unwrap_or_default().to_string();
                if let std::collections::btree_map::Entry::Vacant(e) = report.crashes.entry(site) {
                    let path = save(target, "crash", &input);
                    eprintln!("[{}] CRASH {}\n  {message}", target.name(), path.display());
                    e.insert(path);
                }
            }
        }
        if start.elapsed() >= next_status {
            eprintln!(
                "[{}] {:>4.0} s: {} execs ({:.0}/s), {} outcomes, pool {}, {} crash sites",
                target.name(),
                start.elapsed().as_secs_f64(),
                report.execs,
                report.execs as f64 / start.elapsed().as_secs_f64(),
                outcomes.len(),
                pool.len(),
                report.crashes.len()
            );
            next_status += Duration::from_secs(10);
        }
    }
    eprintln!(
        "[{}] done: {} execs in {:.1} s ({} accepted), {} distinct outcomes, slowest input {:.1?}, {} slow, {} crash sites",
        target.name(),
        report.execs,
        start.elapsed().as_secs_f64(),
        report.accepted,
        outcomes.len(),
        report.slowest,
        report.slow,
        report.crashes.len()
    );
    Ok(report)
}

fn replay(files: &[PathBuf]) -> ExitCode {
    let base_dir = scenario_base_dir();
    let mut failed = false;
    for f in files {
        let target = if f.extension().is_some_and(|x| x == "urdf") {
            Target::Urdf
        } else {
            Target::Scenario
        };
        let data = match std::fs::read(f) {
            Ok(d) => d,
            Err(e) => {
                eprintln!("{}: {e}", f.display());
                failed = true;
                continue;
            }
        };
        match run_one(target, &data, &base_dir) {
            Ok(o) => println!("{}: ok ({o})", f.display()),
            Err(m) => {
                println!("{}: PANIC {m}", f.display());
                failed = true;
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

fn main() -> ExitCode {
    let options = match parse_args() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    panic::set_hook(Box::new(|info| {
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = Some(info.to_string());
        }
    }));
    if !options.replay.is_empty() {
        return replay(&options.replay);
    }
    let mut crashes = 0;
    for target in &options.targets {
        match fuzz(*target, options.seconds, options.seed) {
            Ok(r) => crashes += r.crashes.len(),
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        }
    }
    if crashes > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
