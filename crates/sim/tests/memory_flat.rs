//! Memory stays flat over a long run: a counting global allocator (this test binary only) tracks
//! live bytes and allocation calls while the robot drives — touching walls now and then — for
//! twenty simulated minutes after a warm-up.
//!
//! Finding (rapier2d 0.36): the live heap is flat per step but creeps up by a few hundred bytes
//! over the run, in capacity doublings (+32, +64, +128 B … at doubling step counts). A bare rapier
//! world stepped the same way, without any of our code, shows exactly the same pattern, so it is
//! rapier's (some buffer whose length grows slowly with the step count); our per-step code
//! allocates nothing (checked below).

use cornerbot_sim::physics::{NoiseProfile, PhysicsConfig, PhysicsRobot};
use hal::{MotorCommand, Pose2, Reading, Robot, RobotSpec};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use world::{Polygon, StartSpec, World};

struct Counting;

static LIVE: AtomicI64 = AtomicI64::new(0);
static CALLS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator; only adds counters.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as i64, Ordering::Relaxed);
        CALLS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as i64, Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(new_size as i64 - layout.size() as i64, Ordering::Relaxed);
        CALLS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn live_memory_does_not_grow_per_step() {
    let world = World {
        name: "l-room".into(),
        description: String::new(),
        boundary: Polygon {
            vertices: vec![
                [0.0, 0.0],
                [4.0, 0.0],
                [4.0, 2.0],
                [2.0, 2.0],
                [2.0, 4.0],
                [0.0, 4.0],
            ],
        },
        islands: vec![],
        start: StartSpec::default(),
    };
    let spec = RobotSpec::paper();
    let config = PhysicsConfig {
        max_time_s: 1300.0,
        noise: NoiseProfile::Carpet.params(),
        seed: 3,
        ..PhysicsConfig::default()
    };
    let mut robot = PhysicsRobot::new(&world, &spec, Pose2::new(1.0, 1.0, 0.3), &config).unwrap();
    // Bumps into walls on purpose: 8 s forward (2.4 m, more than the room allows), then back off
    // and turn for 2 s, unless the front ranger sees something far ahead.
    let step = |robot: &mut PhysicsRobot| -> bool {
        let Ok(f) = robot.next_frame() else {
            return false;
        };
        let phase = f.seq % 500;
        let clear = matches!(spec.reading(2, f.ranges[2]), Reading::OutOfRange);
        let wheels = if phase < 400 || clear {
            [1.0, 0.97]
        } else if phase < 450 {
            [-0.6, -0.6]
        } else {
            [-0.7, 0.7]
        };
        robot.apply(&MotorCommand { seq: f.seq, wheels }).unwrap();
        true
    };
    // Warm-up: 100 s, so every scratch buffer reaches its working size.
    for _ in 0..5_000 {
        assert!(step(&mut robot));
    }
    let (live0, calls0, contacts0) = (
        LIVE.load(Ordering::Relaxed),
        CALLS.load(Ordering::Relaxed),
        robot.truth().contact_count,
    );
    let mut frames = 0u64;
    let mut series = Vec::new();
    while step(&mut robot) {
        frames += 1;
        if frames.is_multiple_of(2_500) {
            series.push(LIVE.load(Ordering::Relaxed)); // every 50 simulated seconds
        }
    }
    println!("live bytes every 50 s after warm-up: {series:?}");
    let (live1, calls1) = (LIVE.load(Ordering::Relaxed), CALLS.load(Ordering::Relaxed));
    let truth = robot.truth();
    let steps = frames * 2;
    println!(
        "{frames} frames ({steps} physics steps, {} new contacts): live bytes {live0} -> {live1}, {} allocation calls ({:.3} per step)",
        truth.contact_count - contacts0,
        calls1 - calls0,
        (calls1 - calls0) as f64 / steps as f64
    );
    assert!(
        truth.contact_count > contacts0,
        "the run should touch walls after warm-up"
    );
    // Where the allocation calls come from: a bare rapier world with the same walls and body,
    // stepped the same number of times, makes about as many (so none are ours).
    let bare = bare_rapier_calls_per_step(&world, 30_000);
    println!("bare rapier step: {bare:.3} allocation calls per step");
    // And our robot in free space with every step through the solver, for the like-for-like
    // comparison (free-flight steps do not call rapier, and allocate nothing).
    let big = World {
        boundary: Polygon {
            vertices: vec![[0.0, 0.0], [50.0, 0.0], [50.0, 50.0], [0.0, 50.0]],
        },
        ..world.clone()
    };
    let solver_only = PhysicsConfig {
        free_flight: false,
        ..config
    };
    let mut free =
        PhysicsRobot::new(&big, &spec, Pose2::new(25.0, 25.0, 0.0), &solver_only).unwrap();
    for _ in 0..100 {
        free.next_frame().unwrap();
    }
    let calls0 = CALLS.load(Ordering::Relaxed);
    for _ in 0..5_000 {
        let f = free.next_frame().unwrap();
        free.apply(&MotorCommand {
            seq: f.seq,
            wheels: [0.8, 1.0],
        })
        .unwrap();
    }
    let ours = (CALLS.load(Ordering::Relaxed) - calls0) as f64 / 10_000.0;
    println!("PhysicsRobot in free space: {ours:.3} allocation calls per step");
    assert!(
        ours <= bare + 0.01,
        "our per-step code allocates: {ours} vs rapier's {bare}"
    );
    // Flat: no growth beyond a few buffers (contact pairs, once per wall) over 1200 simulated s.
    assert!(
        live1 - live0 < 16 * 1024,
        "live memory grew by {} bytes",
        live1 - live0
    );
}

fn bare_rapier_calls_per_step(world: &World, steps: u64) -> f64 {
    use rapier2d::prelude::*;
    let mut w = PhysicsWorld {
        gravity: Vector::ZERO,
        ..PhysicsWorld::default()
    };
    w.integration_parameters.dt = 0.01;
    w.integration_parameters.num_solver_iterations = 2;
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    for (a, b) in world.walls() {
        let c = ColliderBuilder::segment(
            Vector::new(a[0] as f32, a[1] as f32),
            Vector::new(b[0] as f32, b[1] as f32),
        );
        w.insert_collider(c, Some(ground));
    }
    let (body, _) = w.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(1.0, 1.0))
            .can_sleep(false),
        ColliderBuilder::cuboid(0.1, 0.09),
    );
    for _ in 0..100 {
        w.step();
    }
    let calls0 = CALLS.load(Ordering::Relaxed);
    for i in 0..steps {
        let b = &mut w.bodies[body];
        let th = b.rotation().angle();
        let v = if (i / 300) % 2 == 0 { 0.3 } else { -0.3 };
        b.set_linvel(Vector::new(th.cos() * v, th.sin() * v), true);
        b.set_angvel(0.3, true);
        w.step();
    }
    (CALLS.load(Ordering::Relaxed) - calls0) as f64 / steps as f64
}
