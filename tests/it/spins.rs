//! Two touching spheres with equal and opposite spins have no slip at the
//! contact, so no tangential force: spins and tangential velocity stay as they
//! were (to rounding, 1e-12 relative).

use crate::common::*;
use ballast::dem::{Interaction, SphereSpec, TimeStep, WorldBuilder};
use glam::DVec3;

#[test]
fn opposite_spins_without_slip_are_kept() {
    let r = 0.02;
    let spin = 30.0;
    let mut b = WorldBuilder::new(config(TimeStep::Auto));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.6, 0.5));
    for (x, w) in [(-r, spin), (r, -spin)] {
        b.sphere(SphereSpec {
            angular_velocity: DVec3::new(0.0, 0.0, w),
            ..SphereSpec::at_rest(r, m, DVec3::new(x * (1.0 - 1e-6), 0.0, 0.0))
        });
    }
    let mut w = b.build().unwrap();
    assert!(w.contact_count() == 1, "the spheres start in contact");
    w.run(2000).unwrap();
    for i in 0..2 {
        let v = w.spheres.velocity[i];
        let omega = w.spheres.angular_velocity[i];
        assert!(
            v.y.abs() < 1e-12 && v.z.abs() < 1e-12,
            "tangential velocity {v}"
        );
        let expect = if i == 0 { spin } else { -spin };
        assert!(rel(omega.z, expect) < 1e-12, "spin {omega}");
        assert!(omega.x.abs() < 1e-12 && omega.y.abs() < 1e-12);
    }
}
