//! perception actor family (in progress).
