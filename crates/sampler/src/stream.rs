//! Per-shot random streams: the draws of a shot depend only on (seed, level, shot).
//!
//! See [`shot_rng`] for the generator and the key derivation.
//!
//! Invariant: distinct (seed, level, shot) triples get distinct ChaCha12 keys
//! (the key derivation is injective), and a stream depends on nothing else.

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

/// Domain-separation tag mixed into the first key word: ASCII `"airgem/1"` (little-endian).
const DOMAIN: u64 = u64::from_le_bytes(*b"airgem/1");

/// Domain-separation tag mixed into the last key word: ASCII `"sampler."` (little-endian).
const DOMAIN_TAIL: u64 = u64::from_le_bytes(*b"sampler.");

/// SplitMix64 finalizer (Stafford Mix13): a bijection of `u64` with full avalanche.
const fn mix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The 32-byte ChaCha key of a shot; see [`shot_rng`] for the construction.
fn shot_key(seed: u64, level: u64, shot: u64) -> [u8; 32] {
    let w0 = mix64(seed ^ DOMAIN);
    let w1 = mix64(level ^ w0);
    let w2 = mix64(shot ^ w1);
    let w3 = mix64(w2 ^ DOMAIN_TAIL);
    let mut key = [0u8; 32];
    for (chunk, word) in key.chunks_exact_mut(8).zip([w0, w1, w2, w3]) {
        chunk.copy_from_slice(&word.to_le_bytes());
    }
    key
}

/// The random generator of one shot.
///
/// `seed` is the experiment's master seed, `level` the index (0-based) of the noise level
/// in the experiment's multiplier sweep, and `shot` the index (0-based) of the shot within
/// that level. The returned generator is a fresh [`ChaCha12Rng`] keyed by an injective,
/// well-mixed function of the triple, positioned at the start of its stream. Its output
/// depends on nothing but the triple, and distinct triples give distinct streams.
///
/// # Generator
///
/// Every shot gets its own [`ChaCha12Rng`] (the 12-round ChaCha stream cipher from
/// `rand_chacha`). ChaCha12 is the algorithm behind `rand`'s `StdRng`: its output is
/// value-stable and portable across platforms (`rand_chacha` tests it against reference
/// vectors), it passes the standard statistical batteries (TestU01 BigCrush, PractRand),
/// and it keeps a wide margin over the best published attacks (7 rounds), while doing
/// 12 rather than ChaCha20's 20 rounds per block: the extra rounds buy cryptographic
/// margin that Monte-Carlo sampling does not need. The
/// type is named explicitly (not `StdRng`) because `StdRng` may change algorithm between
/// `rand` releases.
///
/// # Key derivation
///
/// The 32-byte ChaCha key is built from the triple (seed, level, shot) as four
/// little-endian `u64` words `w0..w3` (bytes `8i..8i+8` hold `w_i`):
///
/// ```text
/// w0 = mix64(seed  ^ DOMAIN)
/// w1 = mix64(level ^ w0)
/// w2 = mix64(shot  ^ w1)
/// w3 = mix64(w2    ^ DOMAIN_TAIL)
/// ```
///
/// where `mix64` is the SplitMix64 finalizer (Stafford's "Mix13": xor-shift 30, multiply
/// by `0xbf58476d1ce4e5b9`, xor-shift 27, multiply by `0x94d049bb133111eb`, xor-shift 31),
/// `DOMAIN` is the ASCII tag `"airgem/1"` and `DOMAIN_TAIL` the tag `"sampler."`, both
/// read as little-endian `u64`. The ChaCha stream id and word position are left at 0.
///
/// * **Injective.** Each step of `mix64` (xor-shift right, multiplication by an odd
///   constant modulo 2^64) is a bijection of `u64`, so the map
///   (seed, level, shot) -> (w0, w1, w2) can be inverted:
///   `seed = mix64⁻¹(w0) ^ DOMAIN`, `level = mix64⁻¹(w1) ^ w0`, `shot = mix64⁻¹(w2) ^ w1`.
///   Distinct triples therefore get distinct keys (exactly, not just with high
///   probability), and distinct ChaCha keys give unrelated (computationally independent)
///   streams.
/// * **Well mixed.** The chaining makes every key word after the first depend on all
///   earlier inputs, and `mix64` has full avalanche, so neighbouring triples such as
///   (s, l, k) and (s, l, k + 1) have unrelated keys even before ChaCha's own diffusion.
/// * **No overlap.** Because every shot has its own key, a shot may consume any number of
///   words (the ziggurat normal sampler rejects a variable number of times) without ever
///   reading into another shot's stream, which a scheme partitioning one stream by word
///   position could not guarantee.
///
/// Since nothing depends on any other shot, any thread count, shard split or resume
/// point reproduces the same rows bit for bit.
pub fn shot_rng(seed: u64, level: u64, shot: u64) -> ChaCha12Rng {
    ChaCha12Rng::from_seed(shot_key(seed, level, shot))
}

/// Domain-separation tag of trial keys: ASCII `"airgem/T"` (little-endian).
const TRIAL_DOMAIN: u64 = u64::from_le_bytes(*b"airgem/T");

/// Which noise of a trial a [`trial_rng`] stream draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrialNoise {
    /// The process noise w_k, carried to the next trial.
    Process,
    /// The execution noise η_k, executed and observed but not carried.
    Execution,
}

/// The random generator of one noise of trial `trial` of sequence
/// `sequence` of level `level` (all 0-based) in a sequence experiment with
/// master seed `seed`.
///
/// The key is four chained words as in [`shot_rng`], over the four inputs:
/// `w0 = mix64(seed ^ "airgem/T")`, `w1 = mix64(level ^ w0)`,
/// `w2 = mix64(sequence ^ w1)`, `w3 = mix64(trial ^ w2)`, which is
/// injective in (seed, level, sequence, trial) by the same inversion. The
/// ChaCha stream id is 1 for [`TrialNoise::Process`] and 2 for
/// [`TrialNoise::Execution`]; every shot stream has id 0, so no trial
/// stream is ever a shot stream and the two noises of a trial are
/// independent. The stream does not depend on the controller, so every
/// controller of an experiment sees the same noise (common random numbers).
pub fn trial_rng(
    seed: u64,
    level: u64,
    sequence: u64,
    trial: u64,
    noise: TrialNoise,
) -> ChaCha12Rng {
    let w0 = mix64(seed ^ TRIAL_DOMAIN);
    let w1 = mix64(level ^ w0);
    let w2 = mix64(sequence ^ w1);
    let w3 = mix64(trial ^ w2);
    let mut key = [0u8; 32];
    for (chunk, word) in key.chunks_exact_mut(8).zip([w0, w1, w2, w3]) {
        chunk.copy_from_slice(&word.to_le_bytes());
    }
    let mut rng = ChaCha12Rng::from_seed(key);
    rng.set_stream(match noise {
        TrialNoise::Process => 1,
        TrialNoise::Execution => 2,
    });
    rng
}

/// What a shot's [`disturbance_rng`] decides, drawn in this order: the
/// uniform that selects the shot for an unexpected load, the uniform that
/// selects it for a force pulse, and the 64-bit key of its motor noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceDraw {
    /// Uniform on [0, 1): the shot carries the load when below its fraction.
    pub load: f64,
    /// Uniform on [0, 1): the shot gets the pulse when below its fraction.
    pub pulse: f64,
    /// The key of the shot's motor noise inside the movement.
    pub motor_key: u64,
}

/// The random generator of a shot's disturbances: the shot's own key
/// ([`shot_rng`]'s, from (seed, level, shot)) on ChaCha stream 3, which no
/// other stream uses (shot streams have id 0 and trial streams other keys),
/// so adding a disturbance to a manifest never changes a shot's task
/// vector.
pub fn disturbance_rng(seed: u64, level: u64, shot: u64) -> ChaCha12Rng {
    let mut rng = shot_rng(seed, level, shot);
    rng.set_stream(3);
    rng
}

/// A shot's [`DisturbanceDraw`]: all three numbers are always drawn, so a
/// shot's selection for one disturbance does not depend on which others
/// the manifest has.
pub fn disturbance_draw(seed: u64, level: u64, shot: u64) -> DisturbanceDraw {
    use rand::RngExt;
    let mut rng = disturbance_rng(seed, level, shot);
    let load = rng.random::<f64>();
    let pulse = rng.random::<f64>();
    let motor_key = rng.random::<u64>();
    DisturbanceDraw {
        load,
        pulse,
        motor_key,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Multiplicative inverse of an odd `a` modulo 2^64 (Newton iteration).
    fn inverse_odd(a: u64) -> u64 {
        let mut x = a; // correct to 3 bits for odd a
        for _ in 0..6 {
            x = x.wrapping_mul(2u64.wrapping_sub(a.wrapping_mul(x)));
        }
        assert_eq!(a.wrapping_mul(x), 1);
        x
    }

    /// Inverse of `x ^= x >> s` for `s >= 1`.
    fn unxorshift(y: u64, s: u32) -> u64 {
        let mut x = y;
        let mut shift = s;
        while shift < 64 {
            x ^= y >> shift;
            shift += s;
        }
        x
    }

    fn unmix64(mut x: u64) -> u64 {
        x = unxorshift(x, 31);
        x = unxorshift(x.wrapping_mul(inverse_odd(0x94d0_49bb_1331_11eb)), 27);
        unxorshift(x.wrapping_mul(inverse_odd(0xbf58_476d_1ce4_e5b9)), 30)
    }

    fn word(key: &[u8; 32], i: usize) -> u64 {
        let mut b = [0u8; 8];
        b.copy_from_slice(&key[8 * i..8 * i + 8]);
        u64::from_le_bytes(b)
    }

    /// The documented inversion recovers the triple, which proves the key is injective.
    #[test]
    fn key_derivation_is_invertible() {
        let values = [0, 1, 2, 3, 42, 1 << 32, u64::MAX - 1, u64::MAX, DOMAIN];
        for &seed in &values {
            for &level in &values {
                for &shot in &values {
                    let key = shot_key(seed, level, shot);
                    let (w0, w1, w2, w3) =
                        (word(&key, 0), word(&key, 1), word(&key, 2), word(&key, 3));
                    assert_eq!(unmix64(w0) ^ DOMAIN, seed);
                    assert_eq!(unmix64(w1) ^ w0, level);
                    assert_eq!(unmix64(w2) ^ w1, shot);
                    assert_eq!(w3, mix64(w2 ^ DOMAIN_TAIL));
                }
            }
        }
    }

    /// Neighbouring shots differ in about half of the key bits (avalanche), in every word.
    #[test]
    fn neighbouring_keys_are_well_mixed() {
        for shot in 0..256u64 {
            let a = shot_key(7, 3, shot);
            let b = shot_key(7, 3, shot + 1);
            for i in 2..4 {
                let flipped = (word(&a, i) ^ word(&b, i)).count_ones();
                assert!(
                    (12..=52).contains(&flipped),
                    "word {i} of shot {shot}: {flipped} bits"
                );
            }
        }
    }

    /// Trial streams depend on every key input and on the noise, and never
    /// equal a shot stream of the same words.
    #[test]
    fn trial_streams_are_distinct_per_input_and_noise() {
        use rand::RngExt;
        let first = |mut r: ChaCha12Rng| -> [u64; 4] { std::array::from_fn(|_| r.random()) };
        let base = first(trial_rng(1, 2, 3, 4, TrialNoise::Process));
        assert_eq!(base, first(trial_rng(1, 2, 3, 4, TrialNoise::Process)));
        for other in [
            trial_rng(0, 2, 3, 4, TrialNoise::Process),
            trial_rng(1, 3, 3, 4, TrialNoise::Process),
            trial_rng(1, 2, 4, 4, TrialNoise::Process),
            trial_rng(1, 2, 3, 5, TrialNoise::Process),
            trial_rng(1, 2, 3, 4, TrialNoise::Execution),
            shot_rng(1, 2, 3),
        ] {
            assert_ne!(base, first(other));
        }
        // Swapping sequence and trial gives another stream.
        assert_ne!(base, first(trial_rng(1, 2, 4, 3, TrialNoise::Process)));
    }

    #[test]
    fn the_disturbance_stream_is_its_own_and_selects_a_fraction() {
        use rand::RngExt;
        // Not the shot's task-vector stream (stream 0 of the same key).
        let mut shot = shot_rng(9, 2, 41);
        let d = disturbance_draw(9, 2, 41);
        assert_ne!(shot.random::<f64>(), d.load);
        assert_eq!(d, disturbance_draw(9, 2, 41));
        // Over 20 000 shots a fraction 0.25 selects 25% within 4.5 binomial
        // SEs (sqrt(0.25 * 0.75 / 20000) = 0.0031), for both uniforms,
        // independently (the joint selection 1/16 likewise).
        let n = 20_000u64;
        let draws: Vec<DisturbanceDraw> = (0..n).map(|s| disturbance_draw(1, 0, s)).collect();
        let frac = |f: &dyn Fn(&DisturbanceDraw) -> bool| {
            draws.iter().filter(|d| f(d)).count() as f64 / n as f64
        };
        let (a, b) = (frac(&|d| d.load < 0.25), frac(&|d| d.pulse < 0.25));
        let both = frac(&|d| d.load < 0.25 && d.pulse < 0.25);
        assert!((a - 0.25).abs() < 4.5 * 0.0031, "{a}");
        assert!((b - 0.25).abs() < 4.5 * 0.0031, "{b}");
        assert!((both - 0.0625).abs() < 4.5 * 0.0017, "{both}");
        let keys: std::collections::HashSet<u64> = draws.iter().map(|d| d.motor_key).collect();
        assert_eq!(keys.len(), n as usize);
    }
}
