use caev_core::scenario::{run, Scenario};
use caev_core::DefenderMode;
fn main() {
    let mut nom = vec![];
    run(&Scenario::nominal(), None, |o| nom.push(*o)).unwrap();
    let mut att = vec![];
    run(&Scenario::case1(DefenderMode::Off), None, |o| att.push(*o)).unwrap();
    for k in [0, 1, 10, 50, 100, 150, 200, 300, 500, 1000, 2000, 5000, 10000, 30000, 59000] {
        let (a, n) = (&att[k], &nom[k]);
        println!("t={:6.2} att: cs={:.1} I={:.2} d={:.2} u={:.2} soc={:.4} | nom: cs={:.1} I={:.2} d={:.2} soc={:.4}", a.time, a.cs_anode, a.current, a.d, a.u, a.soc, n.cs_anode, n.current, n.d, n.soc);
    }
}
