//! Performance metrics of a simulated run.
