use ballast::dem::*;
use glam::DVec3;
fn main() {
    for (phase, div) in [(0.0, 4.0), (0.0, 8.0), (0.0, 16.0)] {
        for e in [0.05] {
            for (name, law) in [("hertz", Interaction::hertz(0.0, e)), ("linear", Interaction::linear(1e6, 8e5, 0.0, e))] {
                let mut b = WorldBuilder::new(WorldConfig { gravity: DVec3::ZERO, domain: Domain::new(DVec3::splat(-1.0), DVec3::splat(1.0)), ..Default::default() });
                let m = b.material(Material { name: "b".into(), density: 2750.0, youngs_modulus: 50e9, poisson: 0.2 });
                b.interaction(m, m, law);
                b.sphere(SphereSpec { velocity: DVec3::new(0.0, 0.0, 1.0), ..SphereSpec::at_rest(0.02, m, DVec3::new(0.0, 0.0, -0.02 - 1e-9)) });
                b.sphere(SphereSpec { velocity: DVec3::new(0.0, 0.0, 0.0), ..SphereSpec::at_rest(0.012, m, DVec3::new(0.0, 0.0, 0.012)) });
                let mut w = b.build().unwrap();
                let dt = w.dt() / div;
                w.set_time_step(TimeStep::Fixed(dt)).unwrap(); w.bodies.position[0].z += phase * dt * 1.0;
                let mut steps = 0; let mut touched = false;
                for _ in 0..1000000 { w.step().unwrap(); if w.max_overlap() > 0.0 { touched = true; steps += 1; } else if touched { break; } }
                println!("phase {phase} {name} e={e}: out {:.5} steps {steps}", w.bodies.velocity[1].z - w.bodies.velocity[0].z);
            }
        }
    }
}
