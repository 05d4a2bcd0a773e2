//! NODATA filling by harmonic (Laplace) interpolation.
//!
//! Each missing sample takes the mean of its four neighbours (fewer at the edges), with the
//! measured samples held fixed: the discrete Laplace equation, solved by Jacobi-preconditioned
//! conjugate gradients. Unlike zeros or the mean, this adds no steps at the hole edges, so it
//! adds no spurious high-frequency power; it does remove the roughness the holes hid, which is
//! why the fill fraction is capped and reported.

use super::{Heightmap, TerrainError};

/// Largest fraction of NODATA samples that [`fill_nodata`] accepts (20%). Beyond it, the filled
/// surface is more interpolation than measurement and its spectrum is visibly too smooth.
pub const MAX_NODATA_FRACTION: f64 = 0.20;

/// Replaces every NaN (NODATA) sample of `map` by the harmonic interpolant of the measured
/// ones; returns how many were filled. Errors if all, or more than [`MAX_NODATA_FRACTION`], are
/// missing.
pub fn fill_nodata(map: &mut Heightmap) -> Result<usize, TerrainError> {
    let (nx, ny) = (map.nx(), map.ny());
    let z = map.samples_mut();
    let unknown: Vec<usize> = (0..z.len()).filter(|&k| z[k].is_nan()).collect();
    if unknown.is_empty() {
        return Ok(0);
    }
    if unknown.len() == z.len() {
        return Err(TerrainError::AllNodata);
    }
    if unknown.len() as f64 > MAX_NODATA_FRACTION * z.len() as f64 {
        return Err(TerrainError::TooMuchNodata {
            missing: unknown.len(),
            total: z.len(),
        });
    }
    let system = LaplaceSystem::new(z, &unknown, nx, ny);
    let x = system.solve();
    for (&k, v) in unknown.iter().zip(x) {
        z[k] = v;
    }
    Ok(unknown.len())
}

/// The Laplace equations of the unknown samples: deg·x_p − Σ unknown neighbours = Σ known ones.
struct LaplaceSystem {
    degree: Vec<f64>,
    /// For each unknown, the indices (into the unknown list) of its unknown neighbours.
    links: Vec<Vec<usize>>,
    rhs: Vec<f64>,
}

impl LaplaceSystem {
    fn new(z: &[f64], unknown: &[usize], nx: usize, ny: usize) -> Self {
        let mut slot = vec![usize::MAX; z.len()];
        for (s, &k) in unknown.iter().enumerate() {
            slot[k] = s;
        }
        let mut degree = Vec::with_capacity(unknown.len());
        let mut links = Vec::with_capacity(unknown.len());
        let mut rhs = Vec::with_capacity(unknown.len());
        for &k in unknown {
            let (i, j) = (k % nx, k / nx);
            let mut nbrs = Vec::with_capacity(4);
            if i > 0 {
                nbrs.push(k - 1);
            }
            if i + 1 < nx {
                nbrs.push(k + 1);
            }
            if j > 0 {
                nbrs.push(k - nx);
            }
            if j + 1 < ny {
                nbrs.push(k + nx);
            }
            degree.push(nbrs.len() as f64);
            rhs.push(
                nbrs.iter()
                    .filter(|&&q| !z[q].is_nan())
                    .map(|&q| z[q])
                    .sum(),
            );
            links.push(
                nbrs.iter()
                    .filter(|&&q| z[q].is_nan())
                    .map(|&q| slot[q])
                    .collect(),
            );
        }
        Self { degree, links, rhs }
    }

    fn apply(&self, x: &[f64], out: &mut [f64]) {
        for (p, o) in out.iter_mut().enumerate() {
            *o = self.degree[p] * x[p] - self.links[p].iter().map(|&q| x[q]).sum::<f64>();
        }
    }

    /// Preconditioned CG. The matrix is symmetric and, since every connected hole touches a
    /// measured sample, positive definite.
    fn solve(&self) -> Vec<f64> {
        let n = self.rhs.len();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut x: Vec<f64> = self
            .rhs
            .iter()
            .zip(&self.degree)
            .map(|(b, d)| b / d)
            .collect();
        let mut ax = vec![0.0; n];
        self.apply(&x, &mut ax);
        let mut r: Vec<f64> = self.rhs.iter().zip(&ax).map(|(b, a)| b - a).collect();
        let mut zr: Vec<f64> = r.iter().zip(&self.degree).map(|(r, d)| r / d).collect();
        let mut p = zr.clone();
        let mut rz = dot(&r, &zr);
        let tol = 1e-24 * dot(&self.rhs, &self.rhs).max(f64::MIN_POSITIVE);
        let mut ap = vec![0.0; n];
        for _ in 0..10 * n + 100 {
            if dot(&r, &r) <= tol {
                break;
            }
            self.apply(&p, &mut ap);
            let alpha = rz / dot(&p, &ap);
            for k in 0..n {
                x[k] += alpha * p[k];
                r[k] -= alpha * ap[k];
                zr[k] = r[k] / self.degree[k];
            }
            let rz_new = dot(&r, &zr);
            let beta = rz_new / rz;
            rz = rz_new;
            for k in 0..n {
                p[k] = zr[k] + beta * p[k];
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn map_from(f: impl Fn(f64, f64) -> f64, holes: &[(usize, usize)]) -> Heightmap {
        let (nx, ny) = (20, 15);
        let mut z: Vec<f64> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| f(i as f64, j as f64))
            .collect();
        for &(i, j) in holes {
            z[j * nx + i] = f64::NAN;
        }
        Heightmap::new(nx, ny, (0.01, 0.01), (0.0, 0.0), z).unwrap()
    }

    #[test]
    fn harmonic_functions_are_filled_exactly() {
        // x² − y² and xy are discrete-harmonic: the fill must reproduce them, edges included.
        let holes: Vec<_> = (3..9).flat_map(|i| (4..10).map(move |j| (i, j))).collect();
        for f in [
            |x: f64, y: f64| x * x - y * y,
            |x: f64, y: f64| 0.5 * x * y + 2.0,
        ] {
            let mut m = map_from(f, &holes);
            assert_eq!(fill_nodata(&mut m).unwrap(), holes.len());
            for &(i, j) in &holes {
                assert_relative_eq!(m.at(i, j), f(i as f64, j as f64), epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn refuses_all_or_too_much_nodata() {
        let all: Vec<_> = (0..20).flat_map(|i| (0..15).map(move |j| (i, j))).collect();
        assert_eq!(
            fill_nodata(&mut map_from(|_, _| 1.0, &all)),
            Err(TerrainError::AllNodata)
        );
        let many: Vec<_> = all.iter().copied().take(100).collect();
        assert!(matches!(
            fill_nodata(&mut map_from(|_, _| 1.0, &many)),
            Err(TerrainError::TooMuchNodata {
                missing: 100,
                total: 300
            })
        ));
    }
}
