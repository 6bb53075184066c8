//! Validated names of skills and nodes (edges, learners), used inside keys.
//!
//! A name is 1–64 characters of `[A-Za-z0-9_.-]`: no `/` (a key separator),
//! no `*`, `$`, `?`, `#`, `@` (zenoh wildcards and reserved characters).

use std::fmt;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A rejected name.
#[derive(Debug, Error, PartialEq)]
#[error("invalid name {0:?}: use 1–64 characters of A–Z a–z 0–9 _ . -")]
pub struct IdError(pub String);

/// A skill, edge or learner name that is safe inside a key expression.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct NodeId(String);

impl NodeId {
    /// Validates `name`.
    pub fn new(name: &str) -> Result<Self, IdError> {
        let ok = !name.is_empty()
            && name.len() <= 64
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-'));
        if ok {
            Ok(Self(name.to_string()))
        } else {
            Err(IdError(name.to_string()))
        }
    }

    /// The name.
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl TryFrom<String> for NodeId {
    type Error = IdError;
    fn try_from(s: String) -> Result<Self, IdError> {
        Self::new(&s)
    }
}

impl From<NodeId> for String {
    fn from(id: NodeId) -> String {
        id.0
    }
}

impl fmt::Display for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::str::FromStr for NodeId {
    type Err = IdError;
    fn from_str(s: &str) -> Result<Self, IdError> {
        Self::new(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_key_syntax() {
        for bad in [
            "",
            "a/b",
            "e*",
            "x$",
            "q?",
            "h#",
            "at@",
            "with space",
            &"x".repeat(65),
        ] {
            assert!(NodeId::new(bad).is_err(), "{bad:?}");
        }
        for good in ["edge-1", "arm2", "learner_0.a"] {
            assert_eq!(
                NodeId::new(good).map(|n| n.to_string()),
                Ok(good.to_string())
            );
        }
    }
}
