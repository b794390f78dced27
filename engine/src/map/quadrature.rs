//! Equal-weight quadrature (semantics §2): the sample points of a cell, either a grid per
//! dimension of cell-centred points (the midpoint when a dimension has one) or seeded uniform
//! points.
//!
//! Random points come from the project's counter-based generator (`crate::random`: SplitMix64
//! over the seed, the region and the point number), so a point depends only on those three
//! numbers: the same map on any thread count, and in every version of ccmt.

use crate::random::{splitmix64, unit};
use crate::space::{CellSpace, RegionId};
use crate::system::SampleBatch;

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Quadrature {
    /// Points per variable; point `i` of `n` in `[lo, hi)` sits at `lo + (i + 1/2)/n (hi - lo)`.
    Grid { points: Vec<u32> },
    /// `count` uniform points per cell.
    Random { count: u32, seed: u64 },
}

impl Quadrature {
    pub fn samples_per_cell(&self) -> u32 {
        match self {
            Quadrature::Grid { points } => points.iter().product(),
            Quadrature::Random { count, .. } => *count,
        }
    }

    /// Writes points `first .. first + batch.lanes` of a regular region's box into the batch,
    /// with the region's modes.
    pub fn fill(
        &self,
        space: &CellSpace,
        region: RegionId,
        first: u32,
        batch: &mut SampleBatch,
        scratch: &mut CellScratch,
    ) {
        space.decode_region(region, &mut scratch.partitions, &mut scratch.modes);
        for (d, v) in space.variables.iter().enumerate() {
            let (lo, hi) = v.range(scratch.partitions[d]);
            scratch.lo[d] = lo;
            scratch.hi[d] = hi;
        }
        for i in 0..batch.lanes {
            let k = first + i as u32;
            match self {
                Quadrature::Grid { points } => {
                    // Mixed radix over the per-variable counts, last variable fastest.
                    let mut rest = k;
                    for d in (0..points.len()).rev() {
                        let n = points[d];
                        let idx = rest % n;
                        rest /= n;
                        let frac = (f64::from(idx) + 0.5) / f64::from(n);
                        let x = scratch.lo[d] + frac * (scratch.hi[d] - scratch.lo[d]);
                        batch.set(d, i, x);
                    }
                }
                Quadrature::Random { seed, .. } => {
                    let dims = space.variables.len() as u64;
                    for d in 0..space.variables.len() {
                        let counter = u64::from(k) * dims + d as u64;
                        let u = unit(mix(*seed, region.0, counter));
                        let (lo, hi) = (scratch.lo[d], scratch.hi[d]);
                        let mut x = lo + u * (hi - lo);
                        if x >= hi {
                            x = hi.next_down();
                        }
                        batch.set(d, i, x);
                    }
                }
            }
            for (m, &value) in scratch.modes.iter().enumerate() {
                batch.set_mode(m, i, value);
            }
        }
    }
}

/// Per-thread buffers for decoding cells.
#[derive(Debug, Clone)]
pub struct CellScratch {
    pub partitions: Vec<u32>,
    pub modes: Vec<u32>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl CellScratch {
    pub fn new(space: &CellSpace) -> Self {
        let l = space.variables.len();
        Self {
            partitions: vec![0; l],
            modes: vec![0; space.modes.len()],
            lo: vec![0.0; l],
            hi: vec![0.0; l],
        }
    }
}

fn mix(seed: u64, region: u64, counter: u64) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ region) ^ counter)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Variable;

    #[test]
    fn grid_points_are_cell_centred() {
        let v = Variable::uniform("x", 0.0, 4.0, 2);
        let space = CellSpace::new(vec![v], vec![], vec![]).unwrap();
        let q = Quadrature::Grid { points: vec![4] };
        let mut batch = SampleBatch::new(1, 0, 4);
        let mut scratch = CellScratch::new(&space);
        q.fill(&space, RegionId(1), 0, &mut batch, &mut scratch);
        assert_eq!(batch.state, vec![2.25, 2.75, 3.25, 3.75]);
    }

    #[test]
    fn grid_points_follow_each_cell_of_a_listed_partition() {
        // Cells of 0.5, 3.5 and 4: the points of each are spread over its own width. Every
        // expected value is a sum of binary fractions, so exact.
        let u = Variable::with_boundaries("u", vec![0.0, 0.5, 4.0, 8.0]).unwrap();
        let y = Variable::uniform("y", 0.0, 2.0, 1);
        let space = CellSpace::new(vec![u, y], vec![], vec![]).unwrap();
        let q = Quadrature::Grid { points: vec![4, 2] };
        let mut batch = SampleBatch::new(2, 0, 8);
        let mut scratch = CellScratch::new(&space);
        let expected_u = [
            [0.0625, 0.1875, 0.3125, 0.4375],
            [0.9375, 1.8125, 2.6875, 3.5625],
            [4.5, 5.5, 6.5, 7.5],
        ];
        for (j, want) in expected_u.iter().enumerate() {
            q.fill(
                &space,
                space.region_of(&[j as u32, 0], &[]),
                0,
                &mut batch,
                &mut scratch,
            );
            // Last variable fastest: u repeats each value for the two points of y.
            for i in 0..8 {
                assert_eq!(batch.get(0, i), want[i / 2], "cell {j}, point {i}");
                assert_eq!(batch.get(1, i), [0.5, 1.5][i % 2], "cell {j}, point {i}");
            }
        }
    }

    #[test]
    fn random_points_fill_a_narrow_listed_cell() {
        let v = Variable::with_boundaries("x", vec![-1.0, 0.001, 0.002, 1.0]).unwrap();
        let space = CellSpace::new(vec![v], vec![], vec![]).unwrap();
        let q = Quadrature::Random {
            count: 1000,
            seed: 4,
        };
        let mut a = SampleBatch::new(1, 0, 1000);
        let mut scratch = CellScratch::new(&space);
        q.fill(&space, RegionId(1), 0, &mut a, &mut scratch);
        assert!(a.state.iter().all(|&x| (0.001..0.002).contains(&x)));
        let mean = a.state.iter().sum::<f64>() / 1000.0;
        // The standard error of the mean of 1000 uniform points over 0.001 is 9e-6.
        assert!((mean - 0.0015).abs() < 5e-5, "mean {mean}");
    }

    #[test]
    fn random_points_stay_inside_and_repeat() {
        let v = Variable::uniform("x", -1.0, 1.0, 3);
        let space = CellSpace::new(vec![v], vec![], vec![]).unwrap();
        let q = Quadrature::Random {
            count: 1000,
            seed: 9,
        };
        let mut a = SampleBatch::new(1, 0, 1000);
        let mut b = SampleBatch::new(1, 0, 500);
        let mut scratch = CellScratch::new(&space);
        q.fill(&space, RegionId(2), 0, &mut a, &mut scratch);
        q.fill(&space, RegionId(2), 500, &mut b, &mut scratch);
        let (lo, hi) = space.variables[0].range(2);
        assert!(a.state.iter().all(|&x| x >= lo && x < hi));
        assert_eq!(&a.state[500..], &b.state[..]);
        let mean = a.state.iter().sum::<f64>() / 1000.0;
        assert!((mean - 0.5 * (lo + hi)).abs() < 0.05, "mean {mean}");
    }
}
