//! Space-filling start points for several optimisations: a maximin Latin hypercube in
//! the variables scaled to their ranges, u = (x − lower)/(upper − lower) in [0, 1].
//!
//! A Latin hypercube of m points cuts each variable's range into m equal strata and puts
//! exactly one point in each, so every variable is sampled across its whole range
//! however many variables there are (a Halton or Sobol sequence of 8 points in 30
//! dimensions is not: its high dimensions, bases above 8, are then nearly collinear).
//! Of `CANDIDATES` hypercubes drawn with the seeded generator, the one whose closest
//! pair of points (the file's design among them) is farthest apart is kept, so that no
//! start repeats another or the file's design.

/// The seed of the starts' generator (issue 16): fixed, so that a study is the same
/// wherever it is run, and a resumed one starts where the first did.
pub(crate) const SEED: u64 = 16;

/// Latin hypercubes drawn, of which the maximin one is kept.
pub(crate) const CANDIDATES: usize = 64;

/// SplitMix64 (Steele, Lea and Flood 2014; Vigna's reference code): a 64-bit generator
/// with a one-word state, enough for sampling starts and exactly reproducible.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1): the top 53 bits as a double's mantissa.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform on 0..n (n ≥ 1), by multiplying the 53-bit fraction (a bias below 2⁻⁵³·n,
    /// which no start point can show).
    fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n - 1)
    }
}

/// A Latin hypercube of `points` points in [0, 1)^`dimension`: in each dimension the
/// strata [k/points, (k+1)/points) are dealt to the points in a random order
/// (Fisher–Yates) and each point placed uniformly within its stratum.
pub(crate) fn latin_hypercube(
    points: usize,
    dimension: usize,
    rng: &mut SplitMix64,
) -> Vec<Vec<f64>> {
    let mut design = vec![vec![0.0; dimension]; points];
    for j in 0..dimension {
        let mut strata: Vec<usize> = (0..points).collect();
        for i in (1..points).rev() {
            let k = rng.below(i + 1);
            strata.swap(i, k);
        }
        for (point, stratum) in design.iter_mut().zip(strata) {
            point[j] = (stratum as f64 + rng.uniform()) / points as f64;
        }
    }
    design
}

/// The smallest Euclidean distance between two of `points` and between any of them and
/// `fixed` (infinite for a single point and no fixed one).
pub(crate) fn closest_pair(points: &[Vec<f64>], fixed: &[f64]) -> f64 {
    let distance = |a: &[f64], b: &[f64]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f64>()
            .sqrt()
    };
    let mut closest = f64::INFINITY;
    for (i, p) in points.iter().enumerate() {
        closest = closest.min(distance(p, fixed));
        for q in &points[..i] {
            closest = closest.min(distance(p, q));
        }
    }
    closest
}

/// `points` start points in [0, 1)^dimension besides `fixed` (the file's design,
/// scaled): of [`CANDIDATES`] Latin hypercubes drawn from `seed`, the first of those
/// whose [`closest_pair`] with `fixed` is largest.
pub(crate) fn maximin_latin_hypercube(points: usize, fixed: &[f64], seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    let mut best: Option<(f64, Vec<Vec<f64>>)> = None;
    for _ in 0..CANDIDATES {
        let candidate = latin_hypercube(points, fixed.len(), &mut rng);
        let spread = closest_pair(&candidate, fixed);
        if best.as_ref().is_none_or(|(s, _)| spread > *s) {
            best = Some((spread, candidate));
        }
    }
    best.map(|(_, design)| design).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first outputs of Vigna's splitmix64.c seeded with 1234567.
    #[test]
    fn splitmix64_matches_the_reference_outputs() {
        let mut rng = SplitMix64::new(1_234_567);
        let expected: [u64; 5] = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn every_stratum_of_every_variable_holds_one_point() {
        let mut rng = SplitMix64::new(SEED);
        for (points, dimension) in [(1, 3), (7, 30), (12, 2)] {
            let design = latin_hypercube(points, dimension, &mut rng);
            assert_eq!(design.len(), points);
            for j in 0..dimension {
                let mut strata: Vec<usize> = design
                    .iter()
                    .map(|p| {
                        assert!((0.0..1.0).contains(&p[j]), "{}", p[j]);
                        (p[j] * points as f64) as usize
                    })
                    .collect();
                strata.sort_unstable();
                assert_eq!(strata, (0..points).collect::<Vec<_>>(), "variable {j}");
            }
        }
    }

    #[test]
    fn the_kept_hypercube_is_the_most_spread_of_the_candidates_and_reproducible() {
        let fixed = vec![0.5; 6];
        let kept = maximin_latin_hypercube(5, &fixed, SEED);
        assert_eq!(kept, maximin_latin_hypercube(5, &fixed, SEED));
        assert_ne!(kept, maximin_latin_hypercube(5, &fixed, SEED + 1));
        let spread = closest_pair(&kept, &fixed);
        let mut rng = SplitMix64::new(SEED);
        let candidates: Vec<f64> = (0..CANDIDATES)
            .map(|_| closest_pair(&latin_hypercube(5, 6, &mut rng), &fixed))
            .collect();
        assert!(candidates.iter().all(|&c| c <= spread));
        assert!(candidates.contains(&spread));
        // Not every candidate is as spread: the choice does something.
        assert!(candidates.iter().any(|&c| c < spread));
    }

    #[test]
    fn the_closest_pair_counts_the_fixed_point() {
        let points = vec![vec![0.0, 0.0], vec![3.0, 4.0]];
        assert_eq!(closest_pair(&points, &[10.0, 10.0]), 5.0);
        assert_eq!(closest_pair(&points, &[0.0, 1.0]), 1.0);
    }
}
