//! Rigid clumps: a free asymmetric top conserves energy and angular momentum
//! (0.1 % over 10⁵ steps) and flips about its intermediate axis only
//! (Dzhanibekov); a clump at rest on a plane stays at rest; a clump hitting a
//! plane with one member rebounds as a sphere of that radius would (0.5 %),
//! on a triangulated plate as on a plane; clumps across periodic boundaries stay
//! rigid and deterministic.

use crate::common::{basalt, config, floor};
use ballast::dem::clump::ClumpSpec;
use ballast::dem::{Interaction, SphereSpec, TimeStep, WorldBuilder, WorldConfig};
use glam::{DQuat, DVec3};

/// Three 20 mm spheres in a row along the principal x axis.
fn rod(position: DVec3, velocity: DVec3, angular_velocity: DVec3, inertia: DVec3) -> ClumpSpec {
    ClumpSpec {
        members: vec![
            (DVec3::new(-0.03, 0.0, 0.0), 0.02),
            (DVec3::ZERO, 0.02),
            (DVec3::new(0.03, 0.0, 0.0), 0.02),
        ],
        material: 0,
        mass: 0.2,
        inertia,
        position,
        orientation: DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 0.5, -0.2),
        velocity,
        angular_velocity,
        surface: None,
    }
}

fn free_top(w_body: DVec3, steps: u64) -> Vec<(f64, DVec3, DVec3)> {
    let mut b = WorldBuilder::new(config(TimeStep::Auto));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let inertia = DVec3::new(1e-4, 2e-4, 3e-4);
    let spec = rod(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, inertia);
    let q = spec.orientation;
    b.clump(ClumpSpec {
        angular_velocity: q * w_body,
        ..spec
    });
    let mut w = b.build().unwrap();
    let mut trace = Vec::new();
    for i in 0..steps {
        if i % 100 == 0 {
            let c = &w.clumps;
            trace.push((
                c.kinetic_energy(),
                c.motion.orientation[0] * c.motion.momentum[0],
                c.motion.momentum[0],
            ));
        }
        w.step().unwrap();
    }
    trace
}

#[test]
fn free_asymmetric_top_conserves_energy_and_angular_momentum() {
    let trace = free_top(DVec3::new(7.0, 3.0, -5.0), 100_000);
    let (e0, l0, _) = trace[0];
    for (e, l, _) in &trace {
        assert!((e - e0).abs() <= 1e-3 * e0, "energy {e} vs {e0}");
        assert!((*l - l0).length() <= 1e-3 * l0.length(), "L {l} vs {l0}");
    }
}

/// Time at which L_y (body frame) first changes sign, by RK4 on Euler's
/// equations dL/dt = L × (L / I) with a step of `h`.
fn euler_first_flip(l0: DVec3, inertia: DVec3, h: f64) -> f64 {
    let rate = |l: DVec3| l.cross(l / inertia);
    let (mut l, mut t) = (l0, 0.0);
    while l.y > 0.0 {
        let k1 = rate(l);
        let k2 = rate(l + k1 * (0.5 * h));
        let k3 = rate(l + k2 * (0.5 * h));
        let k4 = rate(l + k3 * h);
        l += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        t += h;
        assert!(t < 100.0, "no flip in the reference");
    }
    t
}

#[test]
fn rotation_about_the_intermediate_axis_flips_when_theory_says_the_others_do_not() {
    let spin = 40.0;
    let near = |axis: DVec3| axis * spin + DVec3::ONE * (1e-2 * spin);
    let inertia = DVec3::new(1e-4, 2e-4, 3e-4);
    let trace = free_top(near(DVec3::Y), 100_000);
    let l = trace[0].1.length();
    let lowest = trace.iter().map(|t| t.2.y).fold(f64::INFINITY, f64::min);
    assert!(
        lowest < -0.99 * l,
        "no full flip: L_y went down to {lowest} of {l}"
    );
    // the first sign change of L_y, against Euler's equations solved finely
    let dt = trace_dt();
    let first = trace.iter().position(|t| t.2.y < 0.0).unwrap() as f64 * 100.0 * dt;
    let theory = euler_first_flip(trace[0].2, inertia, dt / 20.0);
    assert!(
        (first - theory).abs() <= 0.01 * theory + 100.0 * dt,
        "flip at {first} s, theory {theory} s"
    );
    // smallest (x) and largest (z) axes: stable, the spin stays within a few degrees
    for (axis, k) in [(DVec3::X, 0), (DVec3::Z, 2)] {
        let trace = free_top(near(axis), 100_000);
        let l = trace[0].1.length();
        let least = trace.iter().map(|t| t.2[k]).fold(f64::INFINITY, f64::min);
        assert!(least > 0.99 * l, "axis {k} drifted: {least} of {l}");
    }
}

/// The automatic time step of the free-top world.
fn trace_dt() -> f64 {
    let mut b = WorldBuilder::new(config(TimeStep::Auto));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    b.clump(rod(
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::ONE * 1e-4,
    ));
    b.build().unwrap().dt()
}

#[test]
fn a_clump_at_rest_on_a_plane_stays_at_rest() {
    let cfg = WorldConfig {
        gravity: DVec3::new(0.0, 0.0, -9.81),
        ..config(TimeStep::Auto)
    };
    let mut b = WorldBuilder::new(cfg);
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.6, 0.5));
    // three members in a triangle, all touching the floor
    b.clump(ClumpSpec {
        members: vec![
            (DVec3::new(0.03, 0.0, 0.0), 0.02),
            (DVec3::new(-0.015, 0.026, 0.0), 0.02),
            (DVec3::new(-0.015, -0.026, 0.0), 0.02),
        ],
        material: m,
        mass: 0.25,
        inertia: DVec3::new(1.2e-4, 1.2e-4, 2.2e-4),
        position: DVec3::new(0.0, 0.0, 0.02),
        orientation: DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        surface: None,
    });
    b.wall(floor());
    let mut w = b.build().unwrap();
    w.run(20_000).unwrap(); // it sinks into its contacts and stops
    let settled = w.clumps.motion.position[0];
    let turned = w.clumps.motion.orientation[0];
    w.run(100_000).unwrap();
    let drift = w.clumps.motion.position[0] - settled;
    assert!(drift.truncate().length() < 1e-9, "horizontal creep {drift}");
    assert!(drift.z.abs() < 1e-9, "vertical creep {drift}");
    assert!(
        w.clumps.motion.velocity[0].length() < 1e-7,
        "{}",
        w.clumps.motion.velocity[0]
    );
    assert!(w.clumps.motion.orientation[0].angle_between(turned) < 1e-7);
}

/// Rebound ratio of a sphere (or of a vertical dumbbell clump hitting with its
/// lower member) dropped at 1 m/s onto a plane (or onto a plate of triangles).
fn rebound(clump: bool, mesh: bool, e: f64) -> f64 {
    let v = DVec3::new(0.0, 0.0, -1.0);
    let mut b = WorldBuilder::new(config(TimeStep::Auto));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.0, e));
    // hit away from the plate's triangle edges and vertices
    let at = DVec3::new(0.013, -0.021, 0.0);
    if clump {
        // a vertical dumbbell: the lower member hits, straight below the centre of mass
        b.clump(ClumpSpec {
            members: vec![
                (DVec3::new(0.0, 0.0, -0.04), 0.02),
                (DVec3::new(0.0, 0.0, 0.04), 0.02),
            ],
            material: m,
            mass: 0.2,
            inertia: DVec3::new(2e-4, 2e-4, 4e-5),
            position: at + DVec3::new(0.0, 0.0, 0.0601),
            orientation: DQuat::IDENTITY,
            velocity: v,
            angular_velocity: DVec3::ZERO,
            surface: None,
        });
    } else {
        b.sphere(SphereSpec {
            velocity: v,
            ..SphereSpec::at_rest(0.02, m, at + DVec3::new(0.0, 0.0, 0.0201))
        });
    }
    if mesh {
        let (l, h) = (-0.1, 0.1);
        let plate = [
            [
                DVec3::new(l, l, 0.0),
                DVec3::new(h, l, 0.0),
                DVec3::new(h, h, 0.0),
            ],
            [
                DVec3::new(l, l, 0.0),
                DVec3::new(h, h, 0.0),
                DVec3::new(l, h, 0.0),
            ],
        ];
        let mesh = ballast::dem::TriMesh::from_soup(&plate, 1e-9).unwrap();
        b.wall(ballast::dem::Wall::new(
            ballast::dem::WallShape::Mesh(mesh),
            m,
        ));
    } else {
        b.wall(floor());
    }
    let mut w = b.build().unwrap();
    for _ in 0..200_000 {
        w.step().unwrap();
        let vz = if clump {
            w.clumps.motion.velocity[0].z
        } else {
            w.spheres.velocity[0].z
        };
        if vz > 0.0 && w.contact_count() == 0 {
            return vz / -v.z;
        }
    }
    panic!("no rebound");
}

#[test]
fn a_clump_hitting_with_one_member_rebounds_like_that_sphere() {
    let e = 0.5;
    let (sphere, clump) = (rebound(false, false, e), rebound(true, false, e));
    assert!((sphere - e).abs() < 0.01 * e, "sphere rebounds at {sphere}");
    assert!(
        (clump - sphere).abs() < 0.005 * sphere,
        "clump {clump} vs sphere {sphere}"
    );
    // on a triangulated plate the same as on the plane
    let on_mesh = rebound(true, true, e);
    assert!(
        (on_mesh - clump).abs() < 0.005 * clump,
        "clump on a mesh {on_mesh} vs on a plane {clump}"
    );
}

/// Twelve rods in a box periodic in x and y, thrown onto a floor and each other.
fn rods_world() -> ballast::dem::World {
    let cfg = WorldConfig {
        gravity: DVec3::new(0.0, 0.0, -9.81),
        domain: ballast::dem::Domain::new(DVec3::ZERO, DVec3::new(0.25, 0.25, 0.5))
            .with_periodic([true, true, false]),
        ..WorldConfig::default()
    };
    let mut b = WorldBuilder::new(cfg);
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.6, 0.5));
    for k in 0..12 {
        let (i, j, l) = (k % 2, (k / 2) % 2, k / 4);
        // half of them straddle the periodic boundaries from the start
        let at = DVec3::new(
            0.01 + 0.125 * i as f64,
            0.125 * j as f64,
            0.06 + 0.11 * l as f64,
        );
        let spin = DVec3::new((k % 7) as f64 - 3.0, (k % 5) as f64 - 2.0, 1.0);
        let mut c = rod(
            at,
            DVec3::new(0.3, -0.2, -1.5),
            spin,
            DVec3::new(4e-5, 1.2e-4, 1.3e-4),
        );
        c.material = m;
        c.orientation = DQuat::from_euler(glam::EulerRot::XYZ, 0.7 * k as f64, 0.3 * k as f64, 0.0);
        b.clump(c);
    }
    b.wall(floor());
    b.build().unwrap()
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn clumps_stay_rigid_across_periodic_boundaries_and_are_deterministic() {
    let steps = 60_000;
    let (one, touched) = in_pool(1, || {
        let mut w = rods_world();
        let mut touched = 0;
        for _ in 0..steps / 100 {
            w.run(100).unwrap();
            touched = touched.max(w.contact_count());
        }
        (w, touched)
    });
    let two = in_pool(2, || {
        let mut w = rods_world();
        w.run(steps / 2).unwrap();
        // through a checkpoint's bytes and back
        let ckpt = ballast::run::checkpoint::Checkpoint {
            program: "test".into(),
            scene: String::new(),
            world: w,
            cycle: None,
            stage: None,
        };
        let bytes = ballast::run::checkpoint::encode(&ckpt);
        let mut w = ballast::run::checkpoint::decode(&bytes, std::path::Path::new("mem"))
            .unwrap()
            .world;
        w.run(steps - steps / 2).unwrap();
        w
    });
    assert!(
        touched >= 6,
        "the rods hit the floor and each other ({touched} contacts at most)"
    );
    assert!(
        one.spheres.position == two.spheres.position,
        "positions differ between runs"
    );
    let clump_time = one.timers.total[ballast::dem::timers::StepPart::Clumps as usize];
    assert!(
        clump_time > std::time::Duration::ZERO,
        "the clumps' own passes are timed apart from the sphere kicks"
    );
    assert!(
        one.clumps.motion.momentum == two.clumps.motion.momentum
            && one.clumps.motion.orientation == two.clumps.motion.orientation
    );
    // members keep their distances (minimum image), even those that wrapped
    let d = &one.config.domain;
    for c in 0..one.clumps.len() {
        let p: Vec<DVec3> = one
            .clumps
            .members(c)
            .map(|i| one.spheres.position[i])
            .collect();
        let gap = d.min_image(p[2] - p[0]).length();
        assert!(
            (gap - 0.06).abs() < 1e-12,
            "clump {c}: end members {gap} m apart"
        );
        let arm = d.min_image(p[1] - one.clumps.motion.position[c]).length();
        assert!(
            arm < 1e-12,
            "clump {c}: middle member off the centre by {arm}"
        );
    }
}

/// A run of steps leaves the clump members' velocities to each next step
/// and writes them once at its end: the world it leaves is, to the last
/// bit, the one the same steps taken one call at a time leave, through
/// contacts with the floor and between rods across the periodic faces.
#[test]
fn a_run_of_steps_leaves_the_world_single_steps_leave() {
    let (mut run, mut stepped) = (rods_world(), rods_world());
    let mut touched = 0;
    for _ in 0..40 {
        run.run(997).unwrap();
        for _ in 0..997 {
            stepped.step().unwrap();
        }
        touched = touched.max(run.contact_count());
        let (a, b) = (&run.spheres, &stepped.spheres);
        assert!(
            a.position == b.position
                && a.velocity == b.velocity
                && a.angular_velocity == b.angular_velocity
                && a.force == b.force
                && a.torque == b.torque,
            "the spheres differ at step {}",
            run.steps()
        );
        assert!(
            run.clumps.motion == stepped.clumps.motion,
            "the clumps differ at step {}",
            run.steps()
        );
    }
    assert!(touched >= 6, "the rods touch ({touched} contacts at most)");
}
