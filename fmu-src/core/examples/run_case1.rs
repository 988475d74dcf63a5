//! Runs the benchmark scenario (Case 1, baseline defender, M = 20, 0.01 s) `n` times and prints
//! the process CPU time per run — a load-independent companion to `cargo bench`.
use caev_core::scenario::{run, Scenario};
use caev_core::DefenderMode;
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    // utime is field 14 of /proc/self/stat (index 11 after the command name), in clock ticks.
    f.get(11).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0) / 100.0
}
fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(10);
    let sc = Scenario::case1(DefenderMode::Baseline);
    let c0 = cpu_seconds();
    let t0 = std::time::Instant::now();
    let mut m = 0.0;
    for _ in 0..n {
        m += run(&sc, None, |_| {}).expect("valid scenario").metrics.min_margin;
    }
    let (cpu, wall) = (cpu_seconds() - c0, t0.elapsed().as_secs_f64());
    println!(
        "{n} runs: CPU {:.1} ms/run, wall {:.1} ms/run (check {m:.6})",
        1e3 * cpu / n as f64,
        1e3 * wall / n as f64
    );
}
