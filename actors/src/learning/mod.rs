//! learning actor family (in progress).
