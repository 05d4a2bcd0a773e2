//! Upper bounds of a height map over rectangles, for cheap contact culling.
//!
//! The bilinear surface over a cell never exceeds its four corner samples, so the maximum of the
//! samples of a block of cells bounds the surface over that block. Point queries read the cell's
//! own maximum; blocks of 4 × 4 cells make a query over a wheel's footprint a few dozen
//! lookups, and a second level of 4 × 4 blocks keeps one over a whole body's footprint as few.

use std::sync::atomic::{AtomicU64, Ordering};

use super::Heightmap;

/// Cells per block side.
const BLOCK: usize = 4;

/// A height map with per-block maxima.
#[derive(Debug, Clone)]
pub struct Ground<'a> {
    map: &'a Heightmap,
    /// Distinct for every `Ground::new`, so bounds cached against one ground are never used
    /// on another.
    id: u64,
    /// Blocks along x and y.
    blocks: (usize, usize),
    max: Vec<f64>,
    /// Maxima of each cell's four corners, row-major (for point queries).
    cells: Vec<f64>,
    /// 1/dx and 1/dy.
    inv: (f64, f64),
    /// The map's origin and its last cell indices along x and y (kept here: point queries are
    /// the simulator's innermost loop).
    origin: (f64, f64),
    last_cell: (usize, usize),
    /// Superblocks (BLOCK × BLOCK blocks) along x and y, and their maxima.
    supers: (usize, usize),
    super_max: Vec<f64>,
}

impl<'a> Ground<'a> {
    /// Indexes `map` (one pass over its samples).
    pub fn new(map: &'a Heightmap) -> Self {
        let (cx, cy) = (map.nx() - 1, map.ny() - 1);
        let blocks = (cx.div_ceil(BLOCK), cy.div_ceil(BLOCK));
        let mut max = vec![f64::NEG_INFINITY; blocks.0 * blocks.1];
        for j in 0..map.ny() {
            for i in 0..map.nx() {
                let z = map.at(i, j);
                // A sample is a corner of the cells on both sides of it: it bounds both blocks.
                for bj in [j.saturating_sub(1) / BLOCK, j.min(cy - 1) / BLOCK] {
                    for bi in [i.saturating_sub(1) / BLOCK, i.min(cx - 1) / BLOCK] {
                        let m = &mut max[bj * blocks.0 + bi];
                        *m = m.max(z);
                    }
                }
            }
        }
        // The bilinear surface over a cell lies below its highest corner.
        let mut cells = Vec::with_capacity(cx * cy);
        for j in 0..cy {
            for i in 0..cx {
                let z = [
                    map.at(i, j),
                    map.at(i + 1, j),
                    map.at(i, j + 1),
                    map.at(i + 1, j + 1),
                ];
                cells.push(z.into_iter().fold(f64::NEG_INFINITY, f64::max));
            }
        }
        let supers = (blocks.0.div_ceil(BLOCK), blocks.1.div_ceil(BLOCK));
        let mut super_max = vec![f64::NEG_INFINITY; supers.0 * supers.1];
        for bj in 0..blocks.1 {
            for bi in 0..blocks.0 {
                let m = &mut super_max[(bj / BLOCK) * supers.0 + bi / BLOCK];
                *m = m.max(max[bj * blocks.0 + bi]);
            }
        }
        static NEXT_ID: AtomicU64 = AtomicU64::new(1);
        Self {
            map,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            blocks,
            max,
            cells,
            inv: (1.0 / map.dx(), 1.0 / map.dy()),
            origin: map.origin(),
            last_cell: (cx - 1, cy - 1),
            supers,
            super_max,
        }
    }

    /// The cell (i, j) holding (x, y), clamped to the map. (Truncation is the floor here: the
    /// offset is clamped at zero first, and NaN maps to 0.)
    fn cell(&self, x: f64, y: f64) -> (usize, usize) {
        let (ox, oy) = self.origin;
        let i = (((x - ox) * self.inv.0).max(0.0) as usize).min(self.last_cell.0);
        let j = (((y - oy) * self.inv.1).max(0.0) as usize).min(self.last_cell.1);
        (i, j)
    }

    /// An identity for caches of bounds: unique per [`Ground::new`] (clones share it).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The height map.
    pub fn map(&self) -> &'a Heightmap {
        self.map
    }

    /// An upper bound of the surface height at (x, y): the highest corner of the cell holding
    /// it (one lookup, where the bilinear height needs four).
    pub fn max_at(&self, x: f64, y: f64) -> f64 {
        let (i, j) = self.cell(x, y);
        self.cells[j * (self.last_cell.0 + 1) + i]
    }

    /// An upper bound of the surface height over [x0, x1] × [y0, y1], m (queries beyond the
    /// map see its clamped edge, as [`Heightmap::height`] does).
    pub fn max_in(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        let (i0, j0) = self.cell(x0, y0);
        let (i1, j1) = self.cell(x1, y1);
        let (i0, i1, j0, j1) = (i0 / BLOCK, i1 / BLOCK, j0 / BLOCK, j1 / BLOCK);
        let mut top = f64::NEG_INFINITY;
        if (i1 - i0 + 1) * (j1 - j0 + 1) > 4 * BLOCK * BLOCK {
            // A wide query: superblocks bound it in far fewer lookups, a little more loosely.
            for sj in j0 / BLOCK..=j1 / BLOCK {
                for si in i0 / BLOCK..=i1 / BLOCK {
                    top = top.max(self.super_max[sj * self.supers.0 + si]);
                }
            }
            return top;
        }
        for bj in j0..=j1 {
            for bi in i0..=i1 {
                top = top.max(self.max[bj * self.blocks.0 + bi]);
            }
        }
        top
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_is_never_below_the_surface_and_is_tight_on_a_ramp() {
        let n = 40;
        let z = (0..n * n)
            .map(|k| ((k * 7919) % 101) as f64 * 1e-3)
            .collect();
        let m = Heightmap::new(n, n, (0.01, 0.01), (0.0, 0.0), z).unwrap();
        let g = Ground::new(&m);
        for k in 0..500 {
            let (x, y) = ((k * 37 % 400) as f64 * 1e-3, (k * 53 % 400) as f64 * 1e-3);
            let b = g.max_in(x - 0.02, x + 0.03, y - 0.01, y + 0.02);
            for s in 0..20 {
                let (px, py) = (
                    x - 0.02 + 0.05 * s as f64 / 19.0,
                    y - 0.01 + 0.03 * (s % 7) as f64 / 6.0,
                );
                assert!(
                    m.height(px, py) <= b + 1e-15,
                    "surface above its bound at ({px}, {py})"
                );
            }
        }
        // Wide queries go through the superblocks: still a bound.
        for k in 0..100 {
            let (x, y) = ((k * 37 % 150) as f64 * 1e-3, (k * 53 % 150) as f64 * 1e-3);
            let b = g.max_in(x, x + 0.25, y, y + 0.2);
            for s in 0..200 {
                let (px, py) = (
                    x + 0.25 * (s % 20) as f64 / 19.0,
                    y + 0.2 * (s / 20) as f64 / 9.0,
                );
                assert!(m.height(px, py) <= b + 1e-15, "wide bound at ({px}, {py})");
            }
        }
        let ramp = Heightmap::new(
            n,
            n,
            (0.01, 0.01),
            (0.0, 0.0),
            (0..n * n).map(|k| (k % n) as f64).collect(),
        )
        .unwrap();
        let g = Ground::new(&ramp);
        // Block 0 along x spans cells 0..4, whose corners carry heights 0..=4.
        assert!(g.max_in(0.0, 0.025, 0.1, 0.2) <= 4.0 + 1e-12);
    }
}
