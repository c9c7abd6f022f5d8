//! Frequency-domain analysis: responses, margins, crossovers, Nyquist.
