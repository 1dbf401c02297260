//! glTF scenes (not yet implemented: see issue 3).
