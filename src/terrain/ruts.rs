//! Terrain memory on soil: how far below the original surface each grid node has been pressed
//! (its largest sinkage so far). Per trial, on the terrain's own grid; the surface only goes
//! down, so every bound taken over the original heights stays an upper bound of the soil.

use super::{Ground, Heightmap};

/// A rigid disk pressing soil: centre (m), radius and width (m), and its axle. Its plane is
/// the wheel's: forward horizontal (axle × z), up = forward × axle, so a rolled wheel's rim
/// lies where the soil law found it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Centre, m (world).
    pub centre: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Width, m.
    pub width: f64,
    /// The axle's direction (unit).
    pub axle: [f64; 3],
}

/// The pressed depth of each node of a ground's grid, m (≥ 0), bilinear between nodes.
#[derive(Debug, Clone)]
pub struct Ruts {
    depth: Heightmap,
    ground: u64,
    /// Whether any node has been pressed (a fresh patch reads 0 without a lookup).
    pressed: bool,
}

impl Ruts {
    /// No node pressed yet, on `ground`'s grid.
    pub fn new(ground: &Ground) -> Self {
        let m = ground.map();
        let depth = Heightmap::new(
            m.nx(),
            m.ny(),
            (m.dx(), m.dy()),
            m.origin(),
            vec![0.0; m.nx() * m.ny()],
        )
        .expect("the ground's own grid");
        Self {
            depth,
            ground: ground.id(),
            pressed: false,
        }
    }

    /// The ground these ruts belong to.
    pub fn ground(&self) -> u64 {
        self.ground
    }

    /// The original height of `ground`'s map and the pressed depth at (x, y), m, located once.
    #[inline]
    pub fn height_and_depth(&self, original: &Heightmap, x: f64, y: f64) -> (f64, f64) {
        if self.pressed {
            original.height_pair(&self.depth, x, y)
        } else {
            (original.height(x, y), 0.0)
        }
    }

    /// The pressed depth at (x, y), m.
    #[inline]
    pub fn depth(&self, x: f64, y: f64) -> f64 {
        if self.pressed {
            self.depth.height(x, y)
        } else {
            0.0
        }
    }

    /// The pressed depths as a height map (for figures).
    pub fn map(&self) -> &Heightmap {
        &self.depth
    }

    /// Presses the nodes under `disk` over the part of its rim between along-track offsets
    /// `xi` (m from the centre). The disk is a Bekker plate with one sinkage across its width:
    /// at each offset, the depth of its rim below the original surface on its own line (where
    /// the soil law takes its pressure). Each node within half the width of that rim point,
    /// across the track, is pressed to the larger of its own depth and that one. Not to the
    /// rim's height over the node itself: an asperity beside the line bore nothing, and
    /// cutting it away would sink the line's surface, interpolated between nodes, with no
    /// force to match.
    pub fn press(&mut self, original: &Heightmap, disk: &Disk, xi: (f64, f64)) {
        let Disk {
            centre: c,
            radius: r,
            width: w,
            axle: a,
        } = *disk;
        // The wheel plane (as `wheel_plane`): forward = axle × z, up = forward × axle.
        let f_len = a[0].hypot(a[1]);
        let f = [a[1] / f_len, -a[0] / f_len];
        let u = [f[1] * a[2], -f[0] * a[2], f[0] * a[1] - f[1] * a[0]];
        // Across the track: the axle's horizontal direction (unit).
        let across_dir = [a[0] / f_len, a[1] / f_len];
        let (dx, dy) = (original.dx(), original.dy());
        let (ox, oy) = original.origin();
        // The rim's line shifts across by at most r |u_h| on a rolled wheel.
        let shift = r * u[0].hypot(u[1]);
        let half = 0.5 * w + shift;
        // The footprint's box: corners of the rectangle xi × [−half, half] in the disk's axes.
        let corners = [(xi.0, -half), (xi.0, half), (xi.1, -half), (xi.1, half)];
        let xs = corners.map(|(p, q)| c[0] + p * f[0] + q * across_dir[0]);
        let ys = corners.map(|(p, q)| c[1] + p * f[1] + q * across_dir[1]);
        let span = |v: [f64; 4], o: f64, d: f64, n: usize| {
            let min = v.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            let max = v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
            node_span((min, max), o, d, n)
        };
        let (nx, ny) = (original.nx(), original.ny());
        let (i0, i1) = span(xs, ox, dx, nx);
        let (j0, j1) = span(ys, oy, dy, ny);
        let depth = self.depth.samples_mut();
        for j in j0..j1 {
            // Node coordinates through i64: one conversion instruction on x86-64, where
            // usize takes several (the same value).
            let y = oy + j as i64 as f64 * dy;
            for i in i0..i1 {
                let x = ox + i as i64 as f64 * dx;
                let (px, py) = (x - c[0], y - c[1]);
                let along = px * f[0] + py * f[1];
                if along < xi.0 || along > xi.1 || along.abs() >= r {
                    continue;
                }
                // The rim point at this offset, on the lower half: r sin θ = along.
                let (sin, cos) = (along / r, (1.0 - (along / r).powi(2)).sqrt());
                let rim = [
                    c[0] + r * (sin * f[0] - cos * u[0]),
                    c[1] + r * (sin * f[1] - cos * u[1]),
                    c[2] - r * cos * u[2],
                ];
                let across = (x - rim[0]) * across_dir[0] + (y - rim[1]) * across_dir[1];
                if across.abs() > 0.5 * w {
                    continue;
                }
                let d = original.height(rim[0], rim[1]) - rim[2];
                let k = j * nx + i;
                if d > depth[k] {
                    depth[k] = d;
                    self.pressed = true;
                }
            }
        }
    }

    /// Presses the nodes under a flat plate one sinkage deep: the rectangle centred at
    /// `centre` (x, y, m) of half-length `half_length` along the unit horizontal `along`
    /// and half-width `half_width` across it, each node in it pressed to the larger of its
    /// own depth and `depth` (m below the original surface, as [`Ruts::press`] keeps it).
    /// The footprint of a tyre element bearing on the soil alone (a Bekker plate).
    pub fn press_plate(
        &mut self,
        original: &Heightmap,
        centre: [f64; 2],
        along: [f64; 2],
        (half_length, half_width): (f64, f64),
        depth: f64,
    ) {
        if depth <= 0.0 {
            return;
        }
        let (dx, dy) = (original.dx(), original.dy());
        let (ox, oy) = original.origin();
        let (nx, ny) = (original.nx(), original.ny());
        // The rectangle's bounding box, in node indices.
        let reach_x = half_length * along[0].abs() + half_width * along[1].abs();
        let reach_y = half_length * along[1].abs() + half_width * along[0].abs();
        let (i0, i1) = node_span((centre[0] - reach_x, centre[0] + reach_x), ox, dx, nx);
        let (j0, j1) = node_span((centre[1] - reach_y, centre[1] + reach_y), oy, dy, ny);
        let samples = self.depth.samples_mut();
        for j in j0..j1 {
            let y = oy + j as i64 as f64 * dy - centre[1];
            for i in i0..i1 {
                let x = ox + i as i64 as f64 * dx - centre[0];
                let a = x * along[0] + y * along[1];
                let c = y * along[0] - x * along[1];
                if a.abs() > half_length || c.abs() > half_width {
                    continue;
                }
                let k = j * nx + i;
                if depth > samples[k] {
                    samples[k] = depth;
                    self.pressed = true;
                }
            }
        }
    }
}

/// The nodes of one axis (origin `o`, step `d`, `n` nodes) that lie in [min, max]: the range
/// of their indices, empty where none does.
fn node_span((min, max): (f64, f64), o: f64, d: f64, n: usize) -> (usize, usize) {
    let first = (((min - o) / d).ceil().max(0.0) as usize).min(n);
    let last = ((((max - o) / d).floor()).max(-1.0) + 1.0).min(n as f64) as usize;
    (first, last)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plate's footprint, 10 × 4 mm turned 30° from the x axis, presses exactly the nodes
    /// inside its rectangle to its depth, keeps a deeper node's depth, and leaves the rest.
    #[test]
    fn a_plate_presses_the_nodes_under_its_footprint_to_its_depth() {
        let (n, dx) = (41, 0.001);
        let map = Heightmap::new(n, n, (dx, dx), (-0.02, -0.02), vec![0.0; n * n]).unwrap();
        let mut ruts = Ruts::new(&Ground::new(&map));
        let deep = (20 + 1, 20);
        ruts.depth.samples_mut()[deep.1 * n + deep.0] = 0.005;
        let (cos, sin) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        ruts.press_plate(&map, [0.0, 0.0], [cos, sin], (0.005, 0.002), 0.001);
        let mut inside = 0;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (-0.02 + i as f64 * dx, -0.02 + j as f64 * dx);
                let (a, c) = (x * cos + y * sin, y * cos - x * sin);
                let d = ruts.map().at(i, j);
                if (i, j) == deep {
                    assert!((d - 0.005).abs() < 1e-15, "{d}");
                } else if a.abs() <= 0.005 - 1e-9 && c.abs() <= 0.002 - 1e-9 {
                    assert!((d - 0.001).abs() < 1e-15, "({x}, {y}): {d}");
                    inside += 1;
                } else if a.abs() > 0.005 + 1e-9 || c.abs() > 0.002 + 1e-9 {
                    assert!(d == 0.0, "({x}, {y}): {d}");
                }
            }
        }
        // About the rectangle's area over a node's: 40 mm² / 1 mm².
        assert!((30..=50).contains(&inside), "{inside}");
    }

    /// A wheel standing across a slope of 0.2 is rolled by it: its rim's lowest point lies
    /// r sin φ across from the hub, and r (1 − cos φ) higher than an upright rim's. Pressed
    /// 1 mm into the slope there, the nodes under it take 1 mm, across the disk's width (one
    /// plate), and no node beyond half the width from the rim's line is touched. Pressing as
    /// if the rim were upright under the hub (as before) gives 0.11 mm on the hub's line.
    #[test]
    fn a_rolled_disk_presses_its_own_sinkage_under_its_rim() {
        let (n, dx) = (81, 0.0025);
        let origin = (-0.1, -0.1);
        let z = (0..n * n)
            .map(|k| 0.2 * (origin.1 + (k / n) as f64 * dx))
            .collect();
        let map = Heightmap::new(n, n, (dx, dx), origin, z).unwrap();
        let ground = Ground::new(&map);
        let mut ruts = Ruts::new(&ground);
        let (r, w) = (0.045, 0.011);
        let phi = 0.2f64.atan();
        let axle = [0.0, phi.cos(), phi.sin()];
        // The rim's lowest point, c − r u with u = (0, −sin φ, cos φ), 1 mm below the slope.
        let bottom_y = r * phi.sin();
        let centre_z = 0.2 * bottom_y - 0.001 + r * phi.cos();
        let disk = Disk {
            centre: [0.0, 0.0, centre_z],
            radius: r,
            width: w,
            axle,
        };
        ruts.press(&map, &disk, (-1e-6, 1e-6));
        let mut pressed = 0;
        for j in 0..n {
            let y = origin.1 + j as f64 * dx;
            let d = ruts.map().at(40, j);
            if (y - bottom_y).abs() <= 0.5 * w - 1e-9 {
                assert!((d - 0.001).abs() < 1e-12, "y {y}: {d}");
                pressed += 1;
            } else if (y - bottom_y).abs() > 0.5 * w + 1e-9 {
                assert!(d == 0.0, "y {y}: {d}");
            }
        }
        assert_eq!(pressed, 4, "an 11 mm disk over 2.5 mm nodes");
        // Nothing beyond the along-track range.
        assert!((0..n).all(|j| ruts.map().at(39, j) == 0.0 && ruts.map().at(41, j) == 0.0));
    }
}
