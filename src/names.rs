//! The names enums have in files and on the command line: one spelling each, parsed back with
//! [`std::str::FromStr`], and one error for a name that is none of them.

/// A name that is none of its kind's names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{given:?}: one of {allowed}")]
pub struct UnknownName {
    /// What was given.
    pub given: String,
    /// The names allowed, comma-separated.
    pub allowed: String,
}

/// The element of `all` whose `name` is `given`.
pub(crate) fn parse<T: Copy>(
    all: &[T],
    name: impl Fn(T) -> &'static str,
    given: &str,
) -> Result<T, UnknownName> {
    all.iter()
        .copied()
        .find(|t| name(*t) == given)
        .ok_or_else(|| UnknownName {
            given: given.to_owned(),
            allowed: all.iter().map(|t| name(*t)).collect::<Vec<_>>().join(", "),
        })
}
