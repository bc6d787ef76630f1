//! The linear assignment problem, solved exactly: the Hungarian method with row and
//! column potentials (Kuhn–Munkres, O(n³)).
//!
//! Labelling the stability exponents and tracking the fan diagram's curves both ask
//! which of n candidates belongs to which of n modes as a whole, so that no two take one
//! label and none is left out; a greedy choice, candidate by candidate, does not.

/// The assignment maximising the total score: `rows[i]` is the column given to row `i`,
/// or `None` when there are more rows than columns and row `i` is left out. `score` is
/// rows × columns, each row of the same length; every column is used at most once, and
/// when there are at least as many columns as rows, every row gets one.
pub(crate) fn maximise(score: &[Vec<f64>]) -> Vec<Option<usize>> {
    let rows = score.len();
    let columns = score.first().map_or(0, Vec::len);
    let n = rows.max(columns);
    if n == 0 {
        return Vec::new();
    }
    // Square it with zero scores; minimise the negated score.
    let cost = |i: usize, j: usize| -> f64 {
        if i < rows && j < columns {
            -score[i][j]
        } else {
            0.0
        }
    };
    // 1-based potentials u (rows), v (columns); owner[j] is the row holding column j,
    // column 0 a sentinel for the row being inserted.
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; n + 1];
    let mut owner = vec![0usize; n + 1];
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        owner[0] = i;
        let mut j0 = 0;
        let mut slack = vec![f64::INFINITY; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = owner[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let reduced = cost(i0 - 1, j - 1) - u[i0] - v[j];
                    if reduced < slack[j] {
                        slack[j] = reduced;
                        way[j] = j0;
                    }
                    if slack[j] < delta {
                        delta = slack[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[owner[j]] += delta;
                    v[j] -= delta;
                } else {
                    slack[j] -= delta;
                }
            }
            j0 = j1;
            if owner[j0] == 0 {
                break;
            }
        }
        while j0 != 0 {
            let j1 = way[j0];
            owner[j0] = owner[j1];
            j0 = j1;
        }
    }
    let mut out = vec![None; rows];
    for (column, &row) in owner.iter().enumerate().skip(1) {
        let (i, column) = (row - 1, column - 1);
        if i < rows && column < columns {
            out[i] = Some(column);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::maximise;

    /// A reproducible stream of uniform numbers in [0, 1) (xorshift).
    struct Uniform(u64);

    impl Uniform {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The best total over every injection of the smaller side into the larger.
    fn brute_force(score: &[Vec<f64>]) -> f64 {
        fn best(score: &[Vec<f64>], row: usize, used: &mut Vec<bool>) -> f64 {
            if row == score.len() {
                return 0.0;
            }
            // A row may also go without a column when rows outnumber columns.
            let free_rows = score.len() - row;
            let free_columns = used.iter().filter(|u| !**u).count();
            let mut top = if free_rows > free_columns {
                best(score, row + 1, used)
            } else {
                f64::NEG_INFINITY
            };
            for j in 0..used.len() {
                if !used[j] {
                    used[j] = true;
                    top = top.max(score[row][j] + best(score, row + 1, used));
                    used[j] = false;
                }
            }
            top
        }
        best(score, 0, &mut vec![false; score[0].len()])
    }

    #[test]
    fn matches_brute_force_on_random_matrices() {
        let mut random = Uniform(0x9e37_79b9_7f4a_7c15);
        for case in 0..400 {
            let rows = 1 + case % 7;
            let columns = 1 + (case / 7) % 7;
            // Some cases with ties (scores on a coarse grid), the rest continuous.
            let coarse = case % 3 == 0;
            let score: Vec<Vec<f64>> = (0..rows)
                .map(|_| {
                    (0..columns)
                        .map(|_| {
                            let x = random.next();
                            if coarse { (4.0 * x).floor() } else { x }
                        })
                        .collect()
                })
                .collect();
            let chosen = maximise(&score);
            assert_eq!(chosen.len(), rows);
            let mut used = vec![false; columns];
            let mut total = 0.0;
            for (i, c) in chosen.iter().enumerate() {
                if let Some(j) = *c {
                    assert!(!used[j], "column {j} given twice in {score:?}");
                    used[j] = true;
                    total += score[i][j];
                }
            }
            let assigned = chosen.iter().filter(|c| c.is_some()).count();
            assert_eq!(assigned, rows.min(columns), "{score:?} → {chosen:?}");
            let best = brute_force(&score);
            assert!(
                (total - best).abs() < 1e-12,
                "{score:?}: {total} against the best {best}"
            );
        }
    }

    #[test]
    fn empty_problem_has_no_assignment() {
        assert!(maximise(&[]).is_empty());
    }
}
