//! Exact simulation of the apparatus under a scenario.
