//! Where a wheel element's ray meets the terrain surface (the R_m of eqs 9–10).

use nalgebra::Vector3;

use crate::terrain::{CellPoint, Heightmap};

/// Distance from `origin` along unit `dir` to the terrain surface, capped at `max`, with
/// `rim` = origin + max·dir located: a Newton step from the rim, falling back to a bracketed
/// search ([`bracketed`]) if it strays.
pub(super) fn surface_distance(
    terrain: &Heightmap,
    rim: CellPoint,
    origin: Vector3<f64>,
    dir: Vector3<f64>,
    max: f64,
) -> f64 {
    let gap_from =
        |z: f64, (h, [gx, gy]): (f64, [f64; 2])| (z - h, dir.z - gx * dir.x - gy * dir.y);
    let gap = |r: f64| {
        let p = origin + dir * r;
        gap_from(p.z, terrain.height_gradient(p.x, p.y))
    };
    let (g_max, slope) = gap_from((origin + dir * max).z, terrain.surface(rim));
    if g_max >= 0.0 {
        return max;
    }
    // One Newton step from the rim: the surface is planar within a terrain cell, and the
    // penetration (millimetres) rarely reaches across one, so this is exact on a plane and
    // second-order accurate elsewhere. Grazing rays and steps out of range take the bracket.
    if slope < -0.05 {
        let r = max - g_max / slope;
        if (0.0..=max).contains(&r) {
            return r;
        }
    }
    bracketed(gap, max, g_max)
}

/// Root of `gap` (value and slope) on [0, max], given g_max = gap(max) < 0: Newton steps kept
/// inside a shrinking bracket, bisecting when a step would leave it (quadratic on a smooth
/// stretch, and a kink at the root — a ray crossing a crease between cells — costs a few
/// halvings at most). 0 if the origin is below ground.
pub(super) fn bracketed(gap: impl Fn(f64) -> (f64, f64), max: f64, g_max: f64) -> f64 {
    let (g_lo, _) = gap(0.0);
    if g_lo <= 0.0 {
        return 0.0; // the axis itself is under ground: fully compressed
    }
    let (mut lo, mut hi) = (0.0, max);
    let mut r = max * g_lo / (g_lo - g_max); // the secant through both ends
    for _ in 0..MAX_ROOT_STEPS {
        let (g, slope) = gap(r);
        if g.abs() < ROOT_TOLERANCE {
            return r;
        }
        if g > 0.0 {
            lo = r;
        } else {
            hi = r;
        }
        let newton = r - g / slope;
        r = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    0.5 * (lo + hi)
}

/// A root is taken when the gap is below this, m.
const ROOT_TOLERANCE: f64 = 1e-8;
/// Steps of the bracketed search before it settles for the bracket's middle (bisection alone
/// would shrink a 45 mm bracket to 0.2 µm).
const MAX_ROOT_STEPS: usize = 18;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bracketed_root_search_converges_in_a_few_steps_on_smooth_and_kinked_gaps() {
        let count = std::cell::Cell::new(0);
        let counted = |f: fn(f64) -> (f64, f64)| {
            let c = &count;
            move |r: f64| {
                c.set(c.get() + 1);
                f(r)
            }
        };
        // A ray entering a crease: the gap falls steeply, then slowly past the root at 30 mm.
        let kinked = |r: f64| {
            if r < 0.03 {
                (2.0 * (0.03 - r), -2.0)
            } else {
                (0.05 * (0.03 - r), -0.05)
            }
        };
        // A curved surface: gap = (0.02 − r)(1 + 10 r), root at 20 mm.
        let curved = |r: f64| {
            (
                (0.02 - r) * (1.0 + 10.0 * r),
                -(1.0 + 10.0 * r) + 10.0 * (0.02 - r),
            )
        };
        for (f, root) in [(kinked as fn(f64) -> (f64, f64), 0.03), (curved, 0.02)] {
            count.set(0);
            let r = bracketed(counted(f), 0.045, f(0.045).0);
            assert!((r - root).abs() < 1e-7, "{r} vs {root}");
            assert!(count.get() <= 8, "{} evaluations", count.get());
        }
        // The axis under ground.
        assert_eq!(bracketed(|r| (-0.01 - r, -1.0), 0.045, -0.055).to_bits(), 0);
    }
}
