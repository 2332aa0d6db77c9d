//! What the benchmarks share: the median of timed runs, and the run count (`cargo bench` passes
//! `--bench` and takes `FHF_BENCH_RUNS`, default 30; `cargo test --all-targets` runs each once).

use std::time::Instant;

/// Runs per measurement.
pub fn runs() -> usize {
    if std::env::args().any(|a| a == "--bench") {
        std::env::var("FHF_BENCH_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(30)
    } else {
        1
    }
}

/// Median wall time of `runs` calls of `f` after one warm-up call, ms.
pub fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}
