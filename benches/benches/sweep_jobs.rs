//! How `rig sweep` scales over local cores: the same eight runs with
//! `--jobs 1` and `--jobs N` (N = the machine's cores), alternated over
//! three rounds in one process, reported as the ratio of medians. Runs are
//! independent lives, so the ideal is N×; what is lost goes to the
//! machine's other load and to the last run finishing alone.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use emergent_hil::sweep::{self, Shard, SweepFile, SweepOptions};

const ROUNDS: usize = 3;

fn sweep_file(dir: &Path) -> SweepFile {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = format!(
        "[sweep]\nname = \"jobs-bench\"\nscenario = \"{}\"\nseeds = {{ first = 1, count = 8 }}\n\
         duration_s = 300\n\n[sweep.set]\nexpectations = []\n",
        root.join("scenarios/first-life.toml").display()
    );
    let path = dir.join("jobs-bench.toml");
    std::fs::write(&path, text).expect("write the sweep file");
    SweepFile::load(&path).expect("a valid sweep file")
}

fn time(file: &SweepFile, out: PathBuf, jobs: usize) -> Duration {
    let _ = std::fs::remove_dir_all(&out);
    let started = Instant::now();
    let outcome = sweep::sweep(
        file,
        &SweepOptions {
            out_dir: out.clone(),
            jobs,
            shard: Shard::ALL,
            progress: false,
            build: env!("CARGO_PKG_VERSION").to_owned(),
        },
    )
    .expect("the sweep runs");
    let elapsed = started.elapsed();
    assert!(outcome.failed.is_empty(), "{outcome:?}");
    let _ = std::fs::remove_dir_all(&out);
    elapsed
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` does not: then a
    // single quick round shows the bench still runs.
    let rounds = if std::env::args().any(|a| a == "--bench") {
        ROUNDS
    } else {
        1
    };
    let dir = std::env::temp_dir().join(format!("emergent-jobs-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = sweep_file(&dir);
    let cores = std::thread::available_parallelism().map_or(2, usize::from);
    let (mut one, mut many) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        one.push(time(&file, dir.join(format!("one-{round}")), 1));
        many.push(time(&file, dir.join(format!("many-{round}")), cores));
    }
    let (one, many) = (median(one), median(many));
    println!(
        "sweep_jobs: 8 runs of 300 s (first-life, 240 Hz physics): --jobs 1 {:.2} s, --jobs {cores} {:.2} s: {:.2}x on {cores} cores",
        one.as_secs_f64(),
        many.as_secs_f64(),
        one.as_secs_f64() / many.as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
