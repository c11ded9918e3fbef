//! walk actor family (in progress).
