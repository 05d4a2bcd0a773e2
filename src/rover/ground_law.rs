//! Wheel–ground laws, the narrow phase of wheel contact: what force a touching element feels.
//! The broad phase ([`super::ContactCache`], the culls) decides which elements may touch and
//! never depends on the law, so a new law (Bekker–Wong pressure–sinkage on soft soil, say)
//! is a new variant here, not an edit of the culling code. The patch law of a contact section
//! — the tangential force and its derivatives for the implicit spin solve — is the tyre's
//! ([`super::SectionLaw`], Gim's model today).

/// The normal law of one wheel element, given its deformation h (m) and rate ḣ (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// Rigid ground, the paper's eq 11: a spring and damper along the element's ray,
    /// `k h + c ḣ`, pushing only.
    Elastic {
        /// Element stiffness, N/m.
        stiffness: f64,
        /// Element damping, N·s/m.
        damping: f64,
    },
}

impl NormalLaw {
    /// The element's force magnitude along its ray and the elastic part of it, N.
    #[inline]
    pub fn force(&self, h: f64, h_dot: f64) -> (f64, f64) {
        match *self {
            NormalLaw::Elastic { stiffness, damping } => {
                let elastic = stiffness * h;
                ((elastic + damping * h_dot).max(0.0), elastic)
            }
        }
    }
}
