//! Input-file QA: world files so large that validating them would hang are refused, with the
//! place, before any pairwise check (the mutation fuzz of world files is in
//! `crates/testbed/tests/fuzz_inputs.rs`).

use cornerbot_world::{Problem, World, MAX_WALLS};

/// A world file whose boundary is a regular `n`-gon of radius 100 m, and islands as given.
fn polygon_world(n: usize, islands: &[(f64, usize)]) -> String {
    let ring = |r: f64, n: usize| {
        let v: Vec<String> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                format!("({}, {})", r * a.cos(), r * a.sin())
            })
            .collect();
        format!("[{}]", v.join(", "))
    };
    let islands: String = islands
        .iter()
        .map(|&(r, n)| format!("        {},\n", ring(r, n)))
        .collect();
    format!(
        "World(\n    name: \"many\",\n    boundary: {},\n    islands: [\n{islands}    ],\n)\n",
        ring(100.0, n),
    )
}

#[test]
fn a_world_of_too_many_walls_is_refused_at_once() {
    // Before the limit, validation of this world compared every pair of its walls: about
    // 5 · 10⁷ segment distances here, and hours for a million-vertex file.
    let text = polygon_world(MAX_WALLS + 1, &[]);
    // (Not `unwrap_err`, which would print the whole world.)
    let Err(e) = World::from_ron_str(&text, "many.ron") else {
        panic!("a world of more than MAX_WALLS walls is refused");
    };
    assert!(
        matches!(e.problem(), Some(Problem::TooManyWalls { count }) if *count == MAX_WALLS + 1),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "many.ron:3:15: boundary: the world has {} walls up to here, more than the limit of {MAX_WALLS}",
            MAX_WALLS + 1
        )
    );

    // Islands count too: the island that passes the limit is named.
    let text = polygon_world(6000, &[(10.0, 3000), (50.0, 3000)]);
    let Err(e) = World::from_ron_str(&text, "many.ron") else {
        panic!("islands count towards MAX_WALLS");
    };
    assert!(
        e.to_string()
            .starts_with("many.ron:6:9: island 1: the world has 12000 walls up to here"),
        "{e}"
    );
}

#[test]
fn a_world_of_many_walls_below_the_limit_still_loads() {
    let w = World::from_ron_str(&polygon_world(2000, &[(10.0, 500)]), "many.ron").unwrap();
    assert_eq!(w.boundary.len() + w.islands[0].len(), 2500);
}
