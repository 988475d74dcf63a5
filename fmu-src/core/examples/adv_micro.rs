use caev_core::battery::{Cell, CellParams, SHELL_PAD};
fn main() {
    let c = Cell::new(CellParams::default()).unwrap();
    let map = c.anode.step_map(0.01);
    let mut x = vec![0.0; 20 + 2 * SHELL_PAD];
    x[SHELL_PAD..SHELL_PAD + 20].fill(22000.0);
    let mut y = vec![0.0; 20 + 2 * SHELL_PAD];
    let n = 10_000_000;
    let t0 = std::time::Instant::now();
    for k in 0..n {
        map.advance(
            std::hint::black_box(&x),
            &[1.0, 2.0, 3.0, k as f64 * 1e-9],
            0.0,
            &mut y[SHELL_PAD..SHELL_PAD + 20],
        );
        std::hint::black_box(&mut y);
    }
    println!("advance: {:.1} ns/call ({})", t0.elapsed().as_secs_f64() * 1e9 / n as f64, x[3]);
}
