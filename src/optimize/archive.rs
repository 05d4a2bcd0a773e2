//! The Pareto archive on (success lower bound ↑, mass ↓), or on those and energy per metre ↓
//! when a study asks for the third objective, and its hypervolume.

/// One archived design's objectives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArchivePoint {
    /// The caller's index of the design.
    pub id: usize,
    /// Maximised: the one-sided lower bound of the success rate.
    pub score: f64,
    /// Minimised: mass, kg.
    pub mass: f64,
    /// Minimised when it is an objective: mean energy per metre of its trials, J/m (NaN:
    /// none measured, worse than any measured value).
    pub energy: f64,
}

/// The objectives a front is taken on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objectives {
    /// Success lower bound ↑ and mass ↓.
    #[default]
    SuccessMass,
    /// Those and energy per metre ↓.
    SuccessMassEnergy,
}

impl Objectives {
    /// Whether energy per metre is an objective.
    pub fn energy(self) -> bool {
        self == Objectives::SuccessMassEnergy
    }

    /// Their names in study and result files.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Objectives::SuccessMass => &["success", "mass"],
            Objectives::SuccessMassEnergy => &["success", "mass", "energy"],
        }
    }
}

/// Energy as an objective: NaN (not measured) ranks after every measured value.
pub(crate) fn energy_key(e: f64) -> f64 {
    if e.is_nan() { f64::INFINITY } else { e }
}

/// True if `a` dominates `b` on (score ↑, mass ↓): no worse in both, better in one.
pub fn dominates(a: &ArchivePoint, b: &ArchivePoint) -> bool {
    dominates_on(a, b, Objectives::SuccessMass)
}

/// True if `a` dominates `b` on `objectives`: no worse in each, better in one.
pub fn dominates_on(a: &ArchivePoint, b: &ArchivePoint, objectives: Objectives) -> bool {
    let (ea, eb) = (energy_key(a.energy), energy_key(b.energy));
    let energy = objectives.energy();
    let no_worse = a.score >= b.score && a.mass <= b.mass && (!energy || ea <= eb);
    no_worse && (a.score > b.score || a.mass < b.mass || (energy && ea < eb))
}

/// The area dominated by `front` and bounded by the reference point (score 0, `mass_ref`):
/// the 2-D hypervolume, in (success-rate × kg).
pub fn hypervolume(front: &[ArchivePoint], mass_ref: f64) -> f64 {
    let mut pts: Vec<_> = front
        .iter()
        .filter(|p| p.mass < mass_ref && p.score > 0.0)
        .collect();
    // Sweep by mass ascending over the points that raise the best score (the staircase's
    // steps): each adds a slab from its mass to the next step's at its score. A point that
    // raises nothing splits no slab, so a front with dominated points added (the front on
    // three objectives) has the same steps and the same area to the bit.
    pts.sort_by(|a, b| a.mass.total_cmp(&b.mass).then(b.score.total_cmp(&a.score)));
    let mut steps: Vec<&ArchivePoint> = Vec::new();
    for p in pts {
        if p.score > steps.last().map_or(0.0, |q| q.score) {
            steps.push(p);
        }
    }
    let mut area = 0.0;
    for (i, p) in steps.iter().enumerate() {
        let next = steps.get(i + 1).map_or(mass_ref, |q| q.mass);
        area += p.score * (next - p.mass);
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

    /// The points non-dominated on (score, mass), by mass ascending (ties of both objectives
    /// keep the first).
    pub fn front(&self) -> Vec<ArchivePoint> {
        self.front_on(Objectives::SuccessMass)
    }

    /// The points non-dominated on `objectives`, by mass ascending (ties of every objective
    /// keep the first). The front on three objectives covers the one on two: a point no other
    /// beats on (score, mass) is beaten on the three only by one that ties it there, so every
    /// (score, mass) of the two-objective front is on it; what it adds is dominated on (score,
    /// mass), so the hypervolume is the same.
    pub fn front_on(&self, objectives: Objectives) -> Vec<ArchivePoint> {
        let tied = |p: &ArchivePoint, q: &ArchivePoint| {
            q.score.total_cmp(&p.score).is_eq()
                && q.mass.total_cmp(&p.mass).is_eq()
                && (!objectives.energy()
                    || energy_key(q.energy)
                        .total_cmp(&energy_key(p.energy))
                        .is_eq())
        };
        let mut f: Vec<ArchivePoint> = Vec::new();
        for p in &self.points {
            let duplicate = f.iter().any(|q| tied(p, q));
            if duplicate || self.points.iter().any(|q| dominates_on(q, p, objectives)) {
                continue;
            }
            f.push(*p);
        }
        f.sort_by(|a, b| a.mass.total_cmp(&b.mass));
        f
    }
}
