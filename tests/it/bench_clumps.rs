//! `ballast bench --clumps` on a small bed of `half_track_stones`' stones:
//! the bed is settled by the scene's first stage, timed on each thread
//! count, kept in its checkpoint and read back from it, and a checkpoint of
//! another bed is refused.

use ballast::bench::clumps::{self, ClumpBenchOptions};

#[test]
fn the_clump_bench_times_a_settled_bed_of_stones_and_keeps_it() {
    let dir = tempfile::tempdir().unwrap();
    let settled = dir.path().join("bed.ckpt");
    let opts = ClumpBenchOptions {
        timed_steps: 40,
        repeats: 1,
        threads: vec![1, 2],
        settled: Some(settled.clone()),
        sets: [
            "fills[0].count=24",
            "stages[0].until.min_time=0.005",
            "stages[0].until.max_time=0.01",
        ]
        .map(String::from)
        .to_vec(),
    };
    let first = clumps::run(&opts, |_| {}).unwrap();
    assert_eq!(first.clumps, 24);
    // library stones at the scene's template: tens of spheres each
    assert!(
        first.members > 10 * first.clumps,
        "{} members",
        first.members
    );
    assert!(first.settle_time.is_some() && settled.exists());
    let threads: Vec<usize> = first.timings.iter().map(|t| t.threads).collect();
    assert_eq!(threads, [1, 2]);
    assert!(first
        .timings
        .iter()
        .all(|t| t.particle_steps_per_second > 0.0));
    let text = first.to_string();
    assert!(text.contains("member-sphere-steps/s"), "{text}");

    // the same bed read back, not settled again
    let again = clumps::run(&opts, |_| {}).unwrap();
    assert!(again.settle_time.is_none());
    assert_eq!((again.clumps, again.members), (first.clumps, first.members));

    // a bed settled from other values is not timed as this one
    let other = ClumpBenchOptions {
        sets: vec!["fills[0].count=25".into()],
        ..opts
    };
    let err = clumps::run(&other, |_| {}).unwrap_err();
    assert!(err.contains("--settled-clumps"), "{err}");
}
