//! fusion actor family (in progress).
