//! A shot's draw depends only on (seed, level, shot): not on the order shots are drawn
//! in, nor on which thread draws them; and distinct triples give distinct draws.

mod common;

use std::collections::HashSet;

use airgem_core::task::{TaskVector, N_TASK};
use airgem_sampler::{shot_rng, Distribution, NoiseModel};
use common::{bits, gaussian_all_seven};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SHOTS: u64 = 1000;

fn draws_in_order(model: &NoiseModel, order: &[u64]) -> Vec<[u64; N_TASK]> {
    let mut out = vec![[0u64; N_TASK]; order.len()];
    for &shot in order {
        out[shot as usize] = bits(&model.draw(&TaskVector::TABLE3, 1.0, 9, 2, shot));
    }
    out
}

fn check_order_independence(model: &NoiseModel) {
    let forward: Vec<u64> = (0..SHOTS).collect();
    let backward: Vec<u64> = (0..SHOTS).rev().collect();
    let mut shuffled = forward.clone();
    shuffled.shuffle(&mut ChaCha8Rng::seed_from_u64(12345));
    assert_ne!(shuffled, forward, "the shuffle must actually reorder");

    let reference = draws_in_order(model, &forward);
    assert_eq!(draws_in_order(model, &backward), reference);
    assert_eq!(draws_in_order(model, &shuffled), reference);

    // Four threads, interleaved shards (shot % 4), each thread drawing its shard backwards.
    let threads = 4u64;
    let mut threaded = vec![[0u64; N_TASK]; SHOTS as usize];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    (0..SHOTS)
                        .rev()
                        .filter(|s| s % threads == t)
                        .map(|s| (s, bits(&model.draw(&TaskVector::TABLE3, 1.0, 9, 2, s))))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for handle in handles {
            for (shot, row) in handle.join().expect("thread panicked") {
                threaded[shot as usize] = row;
            }
        }
    });
    assert_eq!(threaded, reference);
}

#[test]
fn gaussian_draws_do_not_depend_on_order_or_threads() {
    check_order_independence(&gaussian_all_seven());
}

#[test]
fn uniform_draws_do_not_depend_on_order_or_threads() {
    let model = NoiseModel::new(Distribution::Uniform01, [Some(0.1); N_TASK], None).expect("valid");
    check_order_independence(&model);
}

/// A few thousand triples, including ones that permute the same three numbers and the
/// extremes of u64, give pairwise distinct draws and distinct raw streams.
#[test]
fn distinct_triples_give_distinct_draws() {
    let mut triples = Vec::new();
    for seed in [0, 1, 2, 42, u64::MAX] {
        for level in 0..8 {
            for shot in 0..100 {
                triples.push((seed, level, shot));
            }
        }
    }
    for (a, b, c) in [(1, 2, 3), (5, 0, 0), (0, 0, u64::MAX), (7, 7, 8)] {
        for t in [
            (a, b, c),
            (a, c, b),
            (b, a, c),
            (b, c, a),
            (c, a, b),
            (c, b, a),
        ] {
            if !triples.contains(&t) {
                triples.push(t);
            }
        }
    }
    assert!(triples.len() > 4000);

    let model = gaussian_all_seven();
    let mut draws = HashSet::new();
    let mut first_words = HashSet::new();
    for &(seed, level, shot) in &triples {
        let q = model.draw(&TaskVector::TABLE3, 1.0, seed, level, shot);
        assert!(
            draws.insert(bits(&q)),
            "draw collision at {:?}",
            (seed, level, shot)
        );
        let mut rng = shot_rng(seed, level, shot);
        let words = [rng.next_u64(), rng.next_u64()];
        assert!(
            first_words.insert(words),
            "stream collision at {:?}",
            (seed, level, shot)
        );
    }
}
