use caev_core::policy::{Policy, Ppo};
use caev_core::scenario::{run, Scenario};
use caev_core::{Attack, Defender, DefenderMode};
use std::sync::Arc;

#[test]
#[ignore]
fn explore() {
    let path = std::env::var("POL").unwrap_or_default();
    let pol: Arc<dyn Defender> = if path.is_empty() {
        Arc::new(Ppo::embedded())
    } else {
        Arc::new(Policy::load(std::path::Path::new(&path)).unwrap())
    };
    let (mut nom, mut rows, mut ora) = (vec![], vec![], vec![]);
    run(&Scenario::nominal(), None, |o| nom.push(*o)).unwrap();
    run(&Scenario::case1(DefenderMode::Oracle), None, |o| ora.push(*o)).unwrap();
    let mut sc = Scenario::case1(DefenderMode::Policy);
    sc.attack = Attack::steps(10.0, -2.0, 0.0);
    run(&sc, Some(pol.clone()), |o| rows.push(*o)).unwrap();
    for k in (0..rows.len()).step_by(50).take(80) {
        let (o, n, q) = (&rows[k], &nom[k], &ora[k]);
        println!(
            "t {:6.2} u {:7.3} e {:7.3} rv {:7.3} I {:8.2} Inom {:8.2} Iora {:8.2} dc {:7.2} dcora {:7.2}",
            o.time,
            o.u_rl,
            o.e,
            o.r_v,
            o.current,
            n.current,
            q.current,
            o.cs_anode - n.cs_anode,
            q.cs_anode - n.cs_anode
        );
    }
    for e in [-2.0, -1.0, -0.5, 0.0, 0.5, 1.0] {
        let v: Vec<String> = [-3.0, -1.0, -0.3, 0.0, 0.3, 1.0, 3.0]
            .iter()
            .map(|r| {
                let o = caev_core::Observation { e, r_v: *r, ..Default::default() };
                format!("{:6.2}", pol.act(&o))
            })
            .collect();
        println!("e {e:5}: {}", v.join(" "));
    }
}
