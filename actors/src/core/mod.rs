//! core actor family (in progress).
