//! A physics run's result names every setting it ran with (the mapper's parameters, the
//! behaviour's, the software version), so a result.json can be traced to its settings without
//! its log: before, it held only the error model and r*, not even β.

use std::path::Path;

use cornerbot_testbed::physics_run::{run_physics, PhysicsRunParams};
use cornerbot_testbed::scenario::Scenario;

#[test]
fn a_result_names_the_mapper_and_behaviour_settings_it_ran_with() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let origin = "scenarios/physics/w2-l-room.ron";
    let text = std::fs::read_to_string(root.join(origin)).unwrap();
    let seed_line = text
        .lines()
        .find(|l| l.trim_start().starts_with("seed:"))
        .unwrap();
    let text = text.replacen(
        seed_line,
        &format!("{seed_line}\n    mapper: (beta: 0.999),\n    behavior: (speed: 0.15),"),
        1,
    );
    let s = Scenario::from_ron_str(&text, origin, &root.join("scenarios/physics")).unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    let mapper = r.mapper.as_ref().expect("a mapper was made");
    assert_eq!(mapper.beta, 0.999);
    assert_eq!(Some(mapper.r_star), r.r_star);
    assert_eq!(mapper.odometry, r.mapper_model);
    assert_eq!(r.behavior.speed, 0.15);
    assert_eq!(r.software_version, env!("CARGO_PKG_VERSION"));
    // In the JSON too, under those names.
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["mapper"]["beta"], 0.999);
    assert_eq!(v["behavior"]["speed"], 0.15);
}
