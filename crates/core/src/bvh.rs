//! Bounding volume hierarchy (not yet implemented: see issue 3).
