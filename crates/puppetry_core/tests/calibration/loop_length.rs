//! The reference loop's length (issue 20, item 2): a take of more cycles than a loop shows by default is looped
//! at most four cycles unless that measures worse than its longest loop on cycles each fit never saw.

use puppetry_core::looping::MAX_LOOP_CYCLES;
use puppetry_core::reference::{LONGEST_LOOP_CYCLES, prepare_reference_judged};
use puppetry_core::tools::author::{biped_walk, walked_on};
use puppetry_core::{Clip, PrepareOptions, Reference, prepare_reference};
use std::cell::RefCell;

/// The authored walk (1 s a cycle) walked on for `cycles` cycles and a half: a raw take of many cycles that
/// does not loop.
fn long_take(cycles: usize) -> Clip {
    let mut take = walked_on(&biped_walk(60.0), 0, cycles);
    take.name = "long_walk".into();
    take
}

fn prepared_with(
    take: Clip,
    options: PrepareOptions,
    judge: &dyn Fn(&Reference) -> Option<f64>,
) -> Reference {
    prepare_reference_judged(take, options, &Default::default(), Some(judge)).unwrap()
}

#[test]
fn a_longer_loop_is_taken_only_where_the_shorter_measures_worse() {
    let take = long_take(9);
    // The judge sees both candidates: at most four cycles, then the longest.
    let seen = RefCell::new(Vec::new());
    let seen = &seen;
    let judge = |score: fn(usize) -> Option<f64>| {
        move |r: &Reference| {
            seen.borrow_mut().push(r.cut.cycles);
            score(r.cut.cycles)
        }
    };
    let worse_short = prepared_with(
        take.clone(),
        PrepareOptions::default(),
        &judge(|c| Some(if c <= MAX_LOOP_CYCLES { 3.0 } else { 2.0 })),
    );
    assert!(
        worse_short.cut.cycles > MAX_LOOP_CYCLES,
        "{}",
        worse_short.describe()
    );
    assert!(worse_short.cut.cycles <= LONGEST_LOOP_CYCLES);
    assert_eq!(seen.borrow().len(), 2, "{:?}", seen.borrow());
    assert!(
        worse_short.describe().contains("3.00 deg"),
        "{}",
        worse_short.describe()
    );
    // Within the tolerance the shorter loop is kept: a player follows a few cycles on screen.
    let close = prepared_with(
        take.clone(),
        PrepareOptions::default(),
        &judge(|c| Some(if c <= MAX_LOOP_CYCLES { 2.15 } else { 2.0 })),
    );
    assert_eq!(close.cut.cycles, MAX_LOOP_CYCLES, "{}", close.describe());
    // The longest not measured: the shorter; the shorter not measured: the longest.
    let unmeasured = prepared_with(
        take.clone(),
        PrepareOptions::default(),
        &judge(|c| (c <= MAX_LOOP_CYCLES).then_some(5.0)),
    );
    assert_eq!(unmeasured.cut.cycles, MAX_LOOP_CYCLES);
    let short_unmeasured = prepared_with(
        take.clone(),
        PrepareOptions::default(),
        &judge(|c| (c > MAX_LOOP_CYCLES).then_some(5.0)),
    );
    assert!(short_unmeasured.cut.cycles > MAX_LOOP_CYCLES);
    // A length asked for is kept, unjudged; so is a take of no more cycles than the default loop.
    seen.borrow_mut().clear();
    let asked = PrepareOptions {
        max_loop_cycles: Some(2),
        ..Default::default()
    };
    let fixed = prepared_with(take.clone(), asked, &judge(|_| Some(1.0)));
    assert_eq!(fixed.cut.cycles, 2);
    let short_take = prepared_with(
        long_take(3),
        PrepareOptions::default(),
        &judge(|_| Some(1.0)),
    );
    assert!(short_take.cut.cycles <= 3);
    assert!(seen.borrow().is_empty(), "judged: {:?}", seen.borrow());
}

#[test]
fn the_self_check_keeps_four_cycles_of_a_steady_take_and_says_why() {
    // Every cycle of this take is the same: four cycles lose nothing against nine.
    let r =
        prepare_reference(long_take(9), PrepareOptions::default(), &Default::default()).unwrap();
    assert_eq!(r.cut.cycles, MAX_LOOP_CYCLES, "{}", r.describe());
    let said = r.describe();
    assert!(said.contains("the take holds 9 whole cycles"), "{said}");
    assert!(said.contains("9 cycles") && said.contains(" deg"), "{said}");
    // The same choice every time: the loop shown and the loop calibrated are the same.
    let again =
        prepare_reference(long_take(9), PrepareOptions::default(), &Default::default()).unwrap();
    assert_eq!(again.cut.start, r.cut.start);
    assert_eq!(again.describe(), said);
}
