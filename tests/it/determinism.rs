//! Bitwise determinism: the same state after N steps for 1 and 2 rayon threads,
//! and between an uninterrupted run and one snapshotted (serde) and restored
//! halfway. The scene exercises friction, rolling resistance, damping, local
//! damping, periodic axes, a floor the bottom layer is bonded to, a moving
//! mesh and a rigid-body box that moves and turns; and again without bonds,
//! where the contact stage reads the near list (`contact::near`), which a
//! snapshot does not keep.

use crate::common::*;
use ballast::dem::clump::Solid;
use ballast::dem::{
    BondStrength, Domain, EffectSwitches, Interaction, Material, Motion, Path, RigidWall,
    SphereSpec, TimeStep, TriMesh, Wall, WallShape, World, WorldBuilder, WorldConfig,
};
use glam::DVec3;

/// The scene, its floor bonded to the bottom layer or not.
fn scene(bonds: bool) -> World {
    let mut b = WorldBuilder::new(WorldConfig {
        domain: Domain::new(DVec3::ZERO, DVec3::new(0.3, 0.2, 0.6))
            .with_periodic([true, true, false]),
        time_step: TimeStep::Auto,
        effects: EffectSwitches {
            rolling_resistance: true,
            local_damping: 0.1,
            bonds,
            ..EffectSwitches::default()
        },
        ..WorldConfig::default()
    });
    let m = b.material(basalt());
    let mut law = Interaction::hertz(0.6, 0.5);
    law.rolling_friction = 0.05;
    b.interaction(m, m, law);
    let glue = b.material(Material {
        name: "glue".into(),
        ..basalt()
    });
    let mut bonded = Interaction::linear(2e6, 1e6, 0.5, 0.5);
    bonded.bond = Some(BondStrength {
        // the bonds made across a gap start stretched (k·gap, up to 4 kN)
        tensile: 1e4,
        shear: 1e4,
        creation_gap: 0.0025,
    });
    b.interaction(m, glue, bonded);
    let mut k = 0u64;
    for i in 0..12 {
        for j in 0..8 {
            for l in 0..12 {
                k += 1;
                let wobble = ((k.wrapping_mul(2654435761) % 1000) as f64 / 1000.0 - 0.5) * 0.004;
                let r = 0.009 + 0.001 * ((k % 3) as f64);
                b.sphere(SphereSpec {
                    velocity: DVec3::new(wobble * 50.0, -wobble * 30.0, 0.0),
                    ..SphereSpec::at_rest(
                        r,
                        m,
                        DVec3::new(
                            0.0125 + i as f64 * 0.02 + wobble,
                            0.0125 + j as f64 * 0.02,
                            0.012 + l as f64 * 0.02,
                        ),
                    )
                });
            }
        }
    }
    b.wall(Wall::new(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        glue,
    ));
    // a box of 0.4 kg above the bed, free to move vertically and to rock
    let lid = box_soup(DVec3::new(0.1, 0.05, 0.28), DVec3::new(0.2, 0.15, 0.31));
    let props = Solid::from_soup(&lid, 1e-12).unwrap().mass_properties();
    b.wall(
        Wall::new(WallShape::Mesh(TriMesh::from_soup(&lid, 1e-12).unwrap()), m)
            .with_pivot(props.centroid)
            .with_motion(Motion::RigidBody(RigidWall {
                inertia: props.inertia * (0.4 / props.volume),
                free_rotation: DVec3::new(1.0, 1.0, 0.0),
                ..RigidWall::translating(0.4, DVec3::ZERO, DVec3::Z)
            })),
    );
    // a vibrating blade pushed into the bed
    let blade = TriMesh::from_soup(
        &[
            [
                DVec3::new(0.1, 0.02, 0.1),
                DVec3::new(0.2, 0.02, 0.1),
                DVec3::new(0.2, 0.18, 0.1),
            ],
            [
                DVec3::new(0.1, 0.02, 0.1),
                DVec3::new(0.2, 0.18, 0.1),
                DVec3::new(0.1, 0.18, 0.1),
            ],
        ],
        1e-9,
    )
    .unwrap();
    b.wall(
        Wall::new(WallShape::Mesh(blade), m).with_motion(Motion::Prescribed {
            path: Path::Sum(vec![
                Path::Translate {
                    velocity: DVec3::new(0.0, 0.0, 0.2),
                },
                Path::Vibrate {
                    direction: DVec3::X,
                    amplitude: 0.002,
                    frequency: 45.0,
                    phase: 0.0,
                },
            ]),
            start_time: 0.0,
            start_pose: Default::default(),
        }),
    );
    b.build().unwrap()
}

fn snapshot(w: &World) -> Vec<u8> {
    bincode::serde::encode_to_vec(w, bincode::config::standard()).unwrap()
}

/// Runs in steps of 500 and returns the world and the contacts seen at each stop.
fn run_with_threads(bonds: bool, threads: usize, steps: u64) -> (World, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut w = scene(bonds);
    let mut seen = 0;
    for _ in 0..steps / 500 {
        pool.install(|| w.run(500)).unwrap();
        seen += w.contact_count();
    }
    (w, seen)
}

#[test]
fn same_bits_for_one_and_two_threads() {
    for bonds in [true, false] {
        let (one, seen) = run_with_threads(bonds, 1, 4000);
        let (two, _) = run_with_threads(bonds, 2, 4000);
        eprintln!("bonds {bonds}: contacts seen at 8 stops: {seen}");
        assert!(
            seen > 800,
            "the scene must be busy: {seen} contacts at 8 stops"
        );
        assert!(
            one.timers.rebuilds > 1,
            "the neighbour list must have been rebuilt"
        );
        let made = (scene(bonds).wall_bonds().count(), one.wall_bonds().count());
        eprintln!("sphere–floor bonds at build and at the end: {made:?}");
        assert_eq!(made.1 > 0, bonds, "the bottom layer is bonded: {made:?}");
        let lid = &one.walls[1];
        assert!(
            lid.pose.offset.z.abs() > 0.01 && lid.pose.rotation.to_scaled_axis().length() > 0.01,
            "the box moved and turned: {:?}",
            lid.pose
        );
        assert_eq!(snapshot(&one), snapshot(&two), "bonds {bonds}");
    }
}

#[test]
fn snapshot_and_restore_continue_bitwise() {
    for bonds in [true, false] {
        let mut straight = scene(bonds);
        straight.run(3000).unwrap();
        let mut first = scene(bonds);
        first.run(1500).unwrap();
        let bytes = snapshot(&first);
        drop(first);
        let (mut resumed, _): (World, usize) =
            bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).unwrap();
        resumed.run(1500).unwrap();
        assert_eq!(resumed.steps(), straight.steps());
        assert_eq!(snapshot(&resumed), snapshot(&straight), "bonds {bonds}");
    }
}
