//! Upper bounds of a height map, for cheap contact culling.
//!
//! The bilinear surface over a cell never exceeds its four corner samples. A point query reads
//! the highest corner of the cell under it (one lookup, where the height itself needs four);
//! a rectangle's bound is the highest sample of the cells meeting it ([`Ground::max_in`]),
//! which contact code keeps between steps with [`KeptMax`] while
//! the rectangles it asks about stay inside the one the bound was taken over. The steepest
//! slopes over a rectangle ([`Ground::slopes_in`]) bound how much the height can change
//! between two of its points, so a contact point known to be some height above the surface
//! stays above it until it has moved that far.

use std::sync::atomic::{AtomicU64, Ordering};

use super::{Heightmap, Soil};

/// The ground a rover drives on: its surface (a height map), its material (rigid or a soil)
/// and the cull index over the surface (the maximum and steepest slopes of each cell).
#[derive(Debug, Clone)]
pub struct Ground<'a> {
    map: &'a Heightmap,
    /// The material: `None` for rigid ground, else soil whose surface is the map until wheels
    /// press it down (the bounds stay upper bounds: soil only goes down).
    soil: Option<Soil>,
    /// Distinct for every `Ground::new`, so bounds kept against one ground are never used on
    /// another.
    id: u64,
    /// Maxima of each cell's four corners, row-major.
    cells: Vec<f64>,
    /// The largest |∂z/∂x| and |∂z/∂y| of the bilinear surface in each cell, row-major.
    slopes: Vec<[f64; 2]>,
    /// The same over each cell and its eight neighbours.
    around: Vec<[f64; 2]>,
    /// 1/dx and 1/dy.
    inv: (f64, f64),
    /// The map's origin and its last cell indices along x and y (kept here: point queries are
    /// the simulator's innermost loop).
    origin: (f64, f64),
    last_cell: (usize, usize),
}

impl<'a> Ground<'a> {
    /// Indexes `map` (one pass over its samples).
    pub fn new(map: &'a Heightmap) -> Self {
        static NEXT_ID: AtomicU64 = AtomicU64::new(1);
        let (cx, cy) = (map.nx() - 1, map.ny() - 1);
        let mut cells = Vec::with_capacity(cx * cy);
        let mut slopes = Vec::with_capacity(cx * cy);
        let inv = (1.0 / map.dx(), 1.0 / map.dy());
        for j in 0..cy {
            for i in 0..cx {
                let z = [
                    map.at(i, j),
                    map.at(i + 1, j),
                    map.at(i, j + 1),
                    map.at(i + 1, j + 1),
                ];
                cells.push(z.into_iter().fold(f64::NEG_INFINITY, f64::max));
                // The bilinear ∂z/∂x in a cell blends its two x-edges' differences, ∂z/∂y its
                // two y-edges'.
                slopes.push([
                    (z[1] - z[0]).abs().max((z[3] - z[2]).abs()) * inv.0,
                    (z[2] - z[0]).abs().max((z[3] - z[1]).abs()) * inv.1,
                ]);
            }
        }
        // Each cell's neighbourhood (itself and the eight around it, clamped at the edges).
        let mut around = vec![[0.0f64; 2]; cx * cy];
        for j in 0..cy {
            for i in 0..cx {
                let mut top = [0.0f64; 2];
                for jj in j.saturating_sub(1)..(j + 2).min(cy) {
                    for s in &slopes[jj * cx + i.saturating_sub(1)..jj * cx + (i + 2).min(cx)] {
                        top = [top[0].max(s[0]), top[1].max(s[1])];
                    }
                }
                around[j * cx + i] = top;
            }
        }
        Self {
            map,
            soil: None,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            around,
            cells,
            slopes,
            inv,
            origin: map.origin(),
            last_cell: (cx - 1, cy - 1),
        }
    }

    /// The cell (i, j) holding (x, y), clamped to the map. (Truncation is the floor here: the
    /// offset is clamped at zero first, and NaN maps to 0.)
    fn cell(&self, x: f64, y: f64) -> (usize, usize) {
        let (ox, oy) = self.origin;
        let i = (((x - ox) * self.inv.0).max(0.0) as i64 as usize).min(self.last_cell.0);
        let j = (((y - oy) * self.inv.1).max(0.0) as i64 as usize).min(self.last_cell.1);
        (i, j)
    }

    /// An identity for kept bounds: unique per [`Ground::new`] (clones share it).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The same ground made of `soil` (`None`: rigid).
    pub fn with_soil(mut self, soil: Option<Soil>) -> Self {
        self.soil = soil;
        self
    }

    /// The ground's soil, `None` if rigid.
    pub fn soil(&self) -> Option<&Soil> {
        self.soil.as_ref()
    }

    /// The height map.
    pub fn map(&self) -> &'a Heightmap {
        self.map
    }

    /// The highest sample of the cells meeting [x0, x1] × [y0, y1], m: the same as
    /// [`Heightmap::max_over`], read from the cell maxima (one lookup a cell, not four corners).
    pub fn max_in(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        let (i0, j0) = self.cell(x0, y0);
        let (i1, j1) = self.cell(x1, y1);
        let nx = self.last_cell.0 + 1;
        let mut top = f64::NEG_INFINITY;
        for row in self.cells[j0 * nx..].chunks(nx).take(j1 + 1 - j0) {
            top = row[i0..=i1].iter().fold(top, |a, &z| a.max(z));
        }
        top
    }

    /// The largest |∂z/∂x| and |∂z/∂y| of the surface over the cells meeting
    /// [x0, x1] × [y0, y1]: between two points of that rectangle the height differs by at
    /// most these times |Δx| and |Δy|.
    pub fn slopes_in(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> [f64; 2] {
        let (i0, j0) = self.cell(x0, y0);
        let (i1, j1) = self.cell(x1, y1);
        let nx = self.last_cell.0 + 1;
        let mut top = [0.0f64; 2];
        for row in self.slopes[j0 * nx..].chunks(nx).take(j1 + 1 - j0) {
            for s in &row[i0..=i1] {
                top = [top[0].max(s[0]), top[1].max(s[1])];
            }
        }
        top
    }

    /// Bounds of |∂z/∂x| and |∂z/∂y| over [x − w, x + w] × [y − w, y + w]: as
    /// [`Ground::slopes_in`], in one lookup (over the neighbourhood of the cell holding
    /// (x, y)) when w is below a cell's size.
    pub fn slopes_near(&self, x: f64, y: f64, w: f64) -> [f64; 2] {
        if w * self.inv.0 < 1.0 && w * self.inv.1 < 1.0 {
            let (i, j) = self.cell(x, y);
            self.around[j * (self.last_cell.0 + 1) + i]
        } else {
            self.slopes_in(x - w, x + w, y - w, y + w)
        }
    }

    /// An upper bound of the surface height at (x, y): the highest corner of the cell holding
    /// it (queries beyond the map see its clamped edge, as [`Heightmap::height`] does).
    pub fn max_at(&self, x: f64, y: f64) -> f64 {
        let (i, j) = self.cell(x, y);
        self.cells[j * (self.last_cell.0 + 1) + i]
    }
}

/// How much wider (m) than asked a bound is taken, so that rounding in a caller's rectangle
/// (its corners computed from the same points in another order) cannot leave a point out.
pub const ROUNDING_MARGIN: f64 = 1e-6;

/// The highest ground over a rectangle, kept from call to call: a contact footprint moves a
/// fraction of a millimetre per step, so a bound taken over it widened by a little stays a
/// bound for many steps.
#[derive(Debug, Clone, Copy)]
pub struct KeptMax {
    ground: u64,
    x: (f64, f64),
    y: (f64, f64),
    top: f64,
}

impl Default for KeptMax {
    fn default() -> Self {
        let nan = (f64::NAN, f64::NAN);
        Self {
            ground: 0,
            x: nan,
            y: nan,
            top: f64::NAN,
        }
    }
}

impl KeptMax {
    /// An upper bound of `ground` over [x.0, x.1] × [y.0, y.1]: the kept one if its rectangle
    /// holds this one, else the exact bound over this one widened by `slack` (m), kept.
    pub fn get(&mut self, ground: &Ground, x: (f64, f64), y: (f64, f64), slack: f64) -> f64 {
        // NaN (never filled) fails the comparisons and refills.
        let inside = self.x.0 <= x.0 && x.1 <= self.x.1 && self.y.0 <= y.0 && y.1 <= self.y.1;
        if !inside || self.ground != ground.id() {
            self.ground = ground.id();
            self.x = (x.0 - slack, x.1 + slack);
            self.y = (y.0 - slack, y.1 + slack);
            // A micrometre more than the kept rectangle absorbs rounding in the callers'.
            let m = ROUNDING_MARGIN;
            self.top = ground.max_in(self.x.0 - m, self.x.1 + m, self.y.0 - m, self.y.1 + m);
        }
        self.top
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_never_below_the_surface_and_kept_ones_follow_the_query() {
        let n = 40;
        let z = (0..n * n)
            .map(|k| ((k * 7919) % 101) as f64 * 1e-3)
            .collect();
        let m = Heightmap::new(n, n, (0.01, 0.01), (0.0, 0.0), z).unwrap();
        let g = Ground::new(&m);
        let mut kept = KeptMax::default();
        for k in 0..500 {
            let (x, y) = ((k * 37 % 400) as f64 * 1e-3, (k * 53 % 400) as f64 * 1e-3);
            let b = kept.get(&g, (x - 0.02, x + 0.03), (y - 0.01, y + 0.02), 0.004);
            for s in 0..20 {
                let (px, py) = (
                    x - 0.02 + 0.05 * s as f64 / 19.0,
                    y - 0.01 + 0.03 * (s % 7) as f64 / 6.0,
                );
                let h = m.height(px, py);
                let (x0, y0) = (px - 0.013, py - 0.004);
                assert_eq!(
                    g.max_in(x0, px, y0, py).to_bits(),
                    m.max_over(x0, px, y0, py).to_bits()
                );
                assert!(h <= b + 1e-15, "surface above its bound at ({px}, {py})");
                assert!(h <= g.max_at(px, py) + 1e-15, "above its cell's bound");
            }
        }
        // Heights within a rectangle differ by at most its slopes times the offsets (pairs
        // along x, along y and oblique), and the bound is attained on a cell's steepest edge.
        let mut seed = 12345u64;
        let mut unit = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tightest = f64::INFINITY;
        for k in 0..6000 {
            let (x, y) = (0.38 * unit(), 0.38 * unit());
            let (w, h) = (0.001 + 0.006 * unit(), 0.001 + 0.006 * unit());
            let [sx, sy] = g.slopes_in(x, x + w, y, y + h);
            // The one-lookup form bounds the rectangle's (here of half-width w/2 < a cell).
            let near = g.slopes_near(x + w / 2.0, y + w / 2.0, w / 2.0);
            let inner = g.slopes_in(x, x + w, y, y + w);
            assert!(
                near[0] >= inner[0] && near[1] >= inner[1],
                "{near:?} < {inner:?}"
            );
            let a = (x + w * unit(), y + h * unit());
            let b = match k % 3 {
                0 => (x + w * unit(), a.1),
                1 => (a.0, y + h * unit()),
                _ => (x + w * unit(), y + h * unit()),
            };
            let change = (m.height(a.0, a.1) - m.height(b.0, b.1)).abs();
            let limit = sx * (a.0 - b.0).abs() + sy * (a.1 - b.1).abs();
            assert!(change <= limit + 1e-12, "{change} > {limit} at {k}");
            tightest = tightest.min((limit - change) / limit.max(1e-300));
        }
        assert!(tightest < 1e-9, "never near the bound: {tightest}");
        // Small moves reuse the kept bound; a move out of its rectangle renews it.
        let mut kept = KeptMax::default();
        assert!(kept.get(&g, (0.1, 0.2), (0.1, 0.2), 0.01).is_finite());
        let taken = kept.x;
        kept.get(&g, (0.105, 0.205), (0.1, 0.2), 0.01);
        assert_eq!(kept.x, taken, "a move inside the kept rectangle renewed it");
        let moved = kept.get(&g, (0.25, 0.3), (0.1, 0.2), 0.01);
        let (x, y) = (kept.x, kept.y);
        assert!(x.0 < 0.25 && x.1 > 0.3, "{x:?}");
        assert_eq!(moved.to_bits(), m.max_over(x.0, x.1, y.0, y.1).to_bits());
        // Another ground is never served a kept bound.
        let flat = Heightmap::new(n, n, (0.01, 0.01), (0.0, 0.0), vec![-1.0; n * n]).unwrap();
        let other = kept.get(&Ground::new(&flat), (0.25, 0.3), (0.1, 0.2), 0.01);
        assert_eq!(other.to_bits(), (-1.0f64).to_bits());
        // The cell bound is the cell's highest corner: exact on a ramp.
        let ramp = Heightmap::new(
            n,
            n,
            (0.01, 0.01),
            (0.0, 0.0),
            (0..n * n).map(|k| (k % n) as f64).collect(),
        )
        .unwrap();
        assert_eq!(
            Ground::new(&ramp).max_at(0.025, 0.1).to_bits(),
            3f64.to_bits()
        );
    }
}
