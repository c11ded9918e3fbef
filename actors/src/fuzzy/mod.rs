//! fuzzy actor family (in progress).
