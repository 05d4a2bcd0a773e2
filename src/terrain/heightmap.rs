//! A regular height grid with bilinear height and normal queries.
//!
//! Heights are stored row-major with row `j` at `y = y0 + j·dy` (south to north) and column `i`
//! at `x = x0 + i·dx`; `(x0, y0)` is the *centre* of the south-west cell. The simulator queries
//! heights between samples, so the surface is the bilinear interpolant of the samples.

use super::TerrainError;

/// A height field sampled on a regular grid. Units: metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Heightmap {
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    x0: f64,
    y0: f64,
    /// 1/dx and 1/dy: queries multiply rather than divide (the simulator makes millions).
    inv: (f64, f64),
    /// The last node's fractional index along x and y, (nx − 1, ny − 1), for the clamp.
    last: (f64, f64),
    z: Vec<f64>,
}

impl Heightmap {
    /// Builds a height map from row-major samples (`z[j * nx + i]`, row 0 southernmost).
    ///
    /// `dx`, `dy` are the sample spacings in m (finite, > 0); `(x0, y0)` is the centre of the
    /// south-west sample in m. Samples may be NaN only in maps that represent a raw scan.
    pub fn new(
        nx: usize,
        ny: usize,
        spacing: (f64, f64),
        origin: (f64, f64),
        z: Vec<f64>,
    ) -> Result<Self, TerrainError> {
        let (dx, dy) = spacing;
        if nx < 2 || ny < 2 {
            return Err(TerrainError::GridTooSmall { nx, ny });
        }
        if z.len() != nx * ny {
            return Err(TerrainError::SampleCount {
                expected: nx * ny,
                got: z.len(),
            });
        }
        for (name, v) in [("dx", dx), ("dy", dy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(TerrainError::Spacing { name, value: v });
            }
        }
        let (x0, y0) = origin;
        Ok(Self {
            nx,
            ny,
            dx,
            dy,
            x0,
            y0,
            inv: (1.0 / dx, 1.0 / dy),
            last: ((nx - 1) as f64, (ny - 1) as f64),
            z,
        })
    }

    /// Number of columns (samples along x).
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of rows (samples along y).
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Sample spacing along x, m.
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// Sample spacing along y, m.
    pub fn dy(&self) -> f64 {
        self.dy
    }

    /// Centre of the south-west sample, m.
    pub fn origin(&self) -> (f64, f64) {
        (self.x0, self.y0)
    }

    /// Patch size (nx·dx, ny·dy), m: the extent one period of the samples covers.
    pub fn size(&self) -> (f64, f64) {
        (self.nx as f64 * self.dx, self.ny as f64 * self.dy)
    }

    /// The samples, row-major, row 0 southernmost.
    pub fn samples(&self) -> &[f64] {
        &self.z
    }

    /// Mutable samples, row-major, row 0 southernmost.
    pub fn samples_mut(&mut self) -> &mut [f64] {
        &mut self.z
    }

    /// Sample at column `i`, row `j`. Panics if out of range.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.z[j * self.nx + i]
    }

    /// x of column `i`, m.
    pub fn x_of(&self, i: usize) -> f64 {
        self.x0 + i as f64 * self.dx
    }

    /// y of row `j`, m.
    pub fn y_of(&self, j: usize) -> f64 {
        self.y0 + j as f64 * self.dy
    }

    /// Range of x and y covered by sample centres, m: ((x_min, x_max), (y_min, y_max)).
    pub fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        (
            (self.x0, self.x_of(self.nx - 1)),
            (self.y0, self.y_of(self.ny - 1)),
        )
    }

    /// Range of x and y covered by the cells, edges included, m: ((x_min, x_max), (y_min, y_max)).
    pub fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let (hx, hy) = (self.dx / 2.0, self.dy / 2.0);
        ((x0 - hx, x1 + hx), (y0 - hy, y1 + hy))
    }

    /// Root-mean-square deviation of the samples from their mean, m.
    pub fn rms(&self) -> f64 {
        let n = self.z.len() as f64;
        let mean = self.z.iter().sum::<f64>() / n;
        (self.z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
    }

    /// Locates (x, y) in the grid: the cell's lower-left indices and the fractions within it.
    /// Points outside the sampled range are clamped onto its edge, so the surface continues
    /// flat beyond the scan rather than wrapping (a scan is not periodic).
    #[inline]
    fn locate(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        // Not `clamp`: its check that the bounds are ordered, and its NaN branch, cost more
        // than the query's arithmetic, a million times a second. (The same values, NaN kept.)
        let fx = clamp_index((x - self.x0) * self.inv.0, self.last.0);
        let fy = clamp_index((y - self.y0) * self.inv.1, self.last.1);
        // Through i64: x86-64 converts to a signed integer in one instruction, to an unsigned
        // one in several (the same value here: fx, fy ≥ 0).
        let i = (fx as i64 as usize).min(self.nx - 2);
        let j = (fy as i64 as usize).min(self.ny - 2);
        // Back through i64 too (one instruction; exact, so the same value).
        (i, j, fx - i as i64 as f64, fy - j as i64 as f64)
    }

    /// Where (x, y) lies on the grid, for [`Heightmap::surface`] (clamped as
    /// [`Heightmap::height`] clamps).
    #[inline]
    pub fn cell_point(&self, x: f64, y: f64) -> CellPoint {
        let (i, j, tx, ty) = self.locate(x, y);
        CellPoint { i, j, tx, ty }
    }

    /// Height of the bilinear surface at (x, y), m.
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (i, j, tx, ty) = self.locate(x, y);
        let [z00, z10, z01, z11] = self.corners(i, j);
        let south = z00 + (z10 - z00) * tx;
        let north = z01 + (z11 - z01) * tx;
        south + (north - south) * ty
    }

    /// Heights of this surface and of `other`, a map on the same grid, at (x, y): one
    /// location for both.
    #[inline]
    pub fn height_pair(&self, other: &Heightmap, x: f64, y: f64) -> (f64, f64) {
        debug_assert!(self.nx == other.nx && self.ny == other.ny && self.inv == other.inv);
        let (i, j, tx, ty) = self.locate(x, y);
        let bilinear = |[z00, z10, z01, z11]: [f64; 4]| {
            let south = z00 + (z10 - z00) * tx;
            let north = z01 + (z11 - z01) * tx;
            south + (north - south) * ty
        };
        (bilinear(self.corners(i, j)), bilinear(other.corners(i, j)))
    }

    /// Height and gradient (∂z/∂x, ∂z/∂y) of the bilinear surface at (x, y).
    #[inline]
    pub fn height_gradient(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        self.surface(self.cell_point(x, y))
    }

    /// Height and gradient of the bilinear surface at a located point.
    #[inline]
    pub fn surface(&self, at: CellPoint) -> (f64, [f64; 2]) {
        let CellPoint { i, j, tx, ty } = at;
        let [z00, z10, z01, z11] = self.corners(i, j);
        let south = z00 + (z10 - z00) * tx;
        let north = z01 + (z11 - z01) * tx;
        let h = south + (north - south) * ty;
        let dzdx = ((z10 - z00) * (1.0 - ty) + (z11 - z01) * ty) * self.inv.0;
        let dzdy = (north - south) * self.inv.1;
        (h, [dzdx, dzdy])
    }

    /// (x, y) located in the cell of `near` if it lies in that cell and inside the grid (the
    /// same as [`Heightmap::cell_point`] would give, without the search).
    #[inline]
    pub fn cell_point_near(&self, near: CellPoint, x: f64, y: f64) -> Option<CellPoint> {
        let tx = (x - self.x0) * self.inv.0 - near.i as f64;
        let ty = (y - self.y0) * self.inv.1 - near.j as f64;
        ((0.0..1.0).contains(&tx) && (0.0..1.0).contains(&ty)).then_some(CellPoint {
            tx,
            ty,
            ..near
        })
    }

    /// Upward unit normal of the bilinear surface at (x, y).
    pub fn normal(&self, x: f64, y: f64) -> [f64; 3] {
        let (_, [gx, gy]) = self.height_gradient(x, y);
        let inv = 1.0 / (1.0 + gx * gx + gy * gy).sqrt();
        [-gx * inv, -gy * inv, inv]
    }

    /// Highest sample of the cells that meet [x0, x1] × [y0, y1]: the exact maximum of the
    /// bilinear surface over those cells (queries beyond the map see its clamped edge).
    pub fn max_over(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        let (i0, j0, _, _) = self.locate(x0, y0);
        let (i1, j1, _, _) = self.locate(x1, y1);
        let mut top = f64::NEG_INFINITY;
        for row in self.z[j0 * self.nx..].chunks(self.nx).take(j1 + 2 - j0) {
            top = row[i0..=i1 + 1].iter().fold(top, |a, &z| a.max(z));
        }
        top
    }

    #[inline]
    fn corners(&self, i: usize, j: usize) -> [f64; 4] {
        let k = j * self.nx + i;
        // Two rows of two: two bounds checks where four indices took four.
        let pair = |at: usize| -> [f64; 2] { self.z[at..at + 2].try_into().expect("two samples") };
        let ([z00, z10], [z01, z11]) = (pair(k), pair(k + self.nx));
        [z00, z10, z01, z11]
    }
}

/// `f` within [0, `last`], NaN kept (as `f64::clamp` does).
#[inline]
fn clamp_index(f: f64, last: f64) -> f64 {
    if f > 0.0 {
        if f < last { f } else { last }
    } else if f.is_nan() {
        f
    } else {
        0.0
    }
}

/// A point located on a [`Heightmap`]'s grid: its cell's lower-left indices and its fractions
/// within that cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPoint {
    i: usize,
    j: usize,
    tx: f64,
    ty: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn plane(a: f64, b: f64) -> Heightmap {
        let (nx, ny) = (7, 5);
        let (dx, dy) = (0.1, 0.2);
        let z = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| a * (i as f64 * dx) + b * (j as f64 * dy)))
            .collect();
        Heightmap::new(nx, ny, (dx, dy), (0.0, 0.0), z).unwrap()
    }

    #[test]
    fn bilinear_reproduces_a_plane_exactly_with_its_normal() {
        let m = plane(0.3, -0.2);
        for &(x, y) in &[(0.05, 0.13), (0.33, 0.71), (0.6, 0.8)] {
            assert_relative_eq!(m.height(x, y), 0.3 * x - 0.2 * y, epsilon = 1e-12);
            let n = m.normal(x, y);
            let k = 1.0 / (1.0f64 + 0.09 + 0.04).sqrt();
            assert_relative_eq!(n[0], -0.3 * k, epsilon = 1e-12);
            assert_relative_eq!(n[1], 0.2 * k, epsilon = 1e-12);
            assert_relative_eq!(n[2], k, epsilon = 1e-12);
        }
    }

    #[test]
    fn queries_outside_the_grid_clamp_to_the_edge() {
        let m = plane(1.0, 0.0);
        assert_relative_eq!(m.height(-5.0, 0.1), 0.0, epsilon = 1e-12);
        assert_relative_eq!(m.height(9.0, 0.1), 0.6, epsilon = 1e-12);
    }

    #[test]
    fn rejects_bad_shapes_and_spacing() {
        assert!(Heightmap::new(1, 4, (1.0, 1.0), (0.0, 0.0), vec![0.0; 4]).is_err());
        assert!(Heightmap::new(2, 2, (1.0, 1.0), (0.0, 0.0), vec![0.0; 3]).is_err());
        assert!(Heightmap::new(2, 2, (0.0, 1.0), (0.0, 0.0), vec![0.0; 4]).is_err());
        assert!(Heightmap::new(2, 2, (1.0, f64::NAN), (0.0, 0.0), vec![0.0; 4]).is_err());
    }
}
