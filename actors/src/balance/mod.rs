//! balance actor family (in progress).
