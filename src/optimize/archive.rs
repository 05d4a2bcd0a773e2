//! The Pareto archive on (success lower bound ↑, mass ↓), and its hypervolume.

/// One archived design's objectives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArchivePoint {
    /// The caller's index of the design.
    pub id: usize,
    /// Maximised: the one-sided lower bound of the success rate.
    pub score: f64,
    /// Minimised: mass, kg.
    pub mass: f64,
}

/// True if `a` dominates `b`: no worse in both objectives, better in one.
pub fn dominates(a: &ArchivePoint, b: &ArchivePoint) -> bool {
    a.score >= b.score && a.mass <= b.mass && (a.score > b.score || a.mass < b.mass)
}

/// The area dominated by `front` and bounded by the reference point (score 0, `mass_ref`):
/// the 2-D hypervolume, in (success-rate × kg).
pub fn hypervolume(front: &[ArchivePoint], mass_ref: f64) -> f64 {
    let mut pts: Vec<_> = front
        .iter()
        .filter(|p| p.mass < mass_ref && p.score > 0.0)
        .collect();
    // Sweep by mass ascending: each point adds a slab from its mass to the next heavier
    // point's, at the best score seen so far.
    pts.sort_by(|a, b| a.mass.total_cmp(&b.mass).then(b.score.total_cmp(&a.score)));
    let mut area = 0.0;
    let mut best: f64 = 0.0;
    for (i, p) in pts.iter().enumerate() {
        best = best.max(p.score);
        let next = pts.get(i + 1).map_or(mass_ref, |q| q.mass);
        area += best * (next - p.mass);
    }
    area
}

/// Every evaluated point, and the non-dominated ones.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Archive {
    points: Vec<ArchivePoint>,
}

impl Archive {
    /// An empty archive.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a point (a design seen again is added again; the front is unaffected).
    pub fn add(&mut self, p: ArchivePoint) {
        self.points.push(p);
    }

    /// Every point, in insertion order.
    pub fn points(&self) -> &[ArchivePoint] {
        &self.points
    }

    /// The non-dominated points, by mass ascending (ties of both objectives keep the first).
    pub fn front(&self) -> Vec<ArchivePoint> {
        let mut f: Vec<ArchivePoint> = Vec::new();
        for p in &self.points {
            let duplicate = f
                .iter()
                .any(|q| q.score.total_cmp(&p.score).is_eq() && q.mass.total_cmp(&p.mass).is_eq());
            if duplicate || self.points.iter().any(|q| dominates(q, p)) {
                continue;
            }
            f.push(*p);
        }
        f.sort_by(|a, b| a.mass.total_cmp(&b.mass));
        f
    }
}
