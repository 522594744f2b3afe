//! The cost model against measured wall time, on scenes it was not fitted
//! on (`ballast::bench::cost::HELD_OUT`: clumps among spheres, and the five
//! stages of the half-track model, spheres with its sleeper and tines),
//! each on one thread and on all: the estimate is within a factor of 1.5 of
//! the wall time of the run (the median of three runs: this shared machine
//! now and then runs the same run half again slower). A test binary of its own: cargo runs test
//! binaries one after another, so these timings have the machine to
//! themselves.

#[test]
fn held_out_scenes_are_estimated_within_a_factor_of_one_and_a_half() {
    // the allocator policy `ballast` itself runs under: without it the
    // neighbour rebuilds of a small world on two threads take half again
    // as long, a cost of this test binary, not of the program
    ballast::allocator::fix_large_block_threshold();
    let rows = ballast::bench::cost::held_out_scenes(3, |line| eprintln!("{line}")).unwrap();
    let threads = rayon::current_num_threads();
    assert_eq!(rows.len(), if threads > 1 { 4 } else { 2 });
    let mut off = Vec::new();
    for r in &rows {
        let ratio = r.estimated / r.measured;
        eprintln!(
            "{} on {} thread(s): estimated {:.2} s, measured {:.2} s, ratio {ratio:.2}",
            r.name, r.threads, r.estimated, r.measured
        );
        if !(1.0 / 1.5..=1.5).contains(&ratio) {
            off.push(format!(
                "{} on {} thread(s): ratio {ratio:.2}",
                r.name, r.threads
            ));
        }
    }
    assert!(
        off.is_empty(),
        "outside a factor of 1.5: {}",
        off.join("; ")
    );
}
