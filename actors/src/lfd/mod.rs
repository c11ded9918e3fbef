//! lfd actor family (in progress).
