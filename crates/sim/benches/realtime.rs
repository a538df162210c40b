use rapier2d::prelude::*;
use std::time::Instant;
fn main() {
    let mut w = PhysicsWorld::default();
    w.gravity = Vector::ZERO;
    w.integration_parameters.dt = 0.01;
    // 12 x 30 box with 40 segments
    let pts = [(0.0f32,0.0f32),(12.0,0.0),(12.0,30.0),(0.0,30.0)];
    let ground = w.insert_body(RigidBodyBuilder::fixed());
    for i in 0..4 { let a = pts[i]; let b = pts[(i+1)%4];
        for k in 0..10 { let t0 = k as f32/10.0; let t1=(k+1) as f32/10.0;
            let p0 = Vector::new(a.0+(b.0-a.0)*t0, a.1+(b.1-a.1)*t0);
            let p1 = Vector::new(a.0+(b.0-a.0)*t1, a.1+(b.1-a.1)*t1);
            w.insert_collider(ColliderBuilder::segment(p0,p1), Some(ground)); } }
    let (body, _c) = w.insert(RigidBodyBuilder::dynamic().translation(Vector::new(6.0,15.0)).can_sleep(false), ColliderBuilder::cuboid(0.1,0.09));
    let n = 200_000;
    let t = Instant::now();
    for i in 0..n {
        let b = &mut w.bodies[body];
        let th = b.rotation().angle();
        let v = if (i / 500) % 2 == 0 { 0.3 } else { -0.3 };
        b.set_linvel(Vector::new(th.cos()*v, th.sin()*v), true);
        b.set_angvel(0.2, true);
        w.step();
    }
    let el = t.elapsed().as_secs_f64();
    println!("{:.2} us/step pos {:?}", el/n as f64*1e6, w.bodies[body].translation());
    let qp = w.query_pipeline_with_filter(QueryFilter::only_fixed());
    let t = Instant::now(); let mut s = 0.0;
    for i in 0..1_000_000 { let a = i as f32*0.001; let ray = Ray::new(Vector::new(6.0,15.0), Vector::new(a.cos(), a.sin()));
      if let Some((_h,toi)) = qp.cast_ray(&ray, 1.5, true) { s += toi; } }
    println!("{:.3} us/ray {s}", t.elapsed().as_secs_f64());
}
