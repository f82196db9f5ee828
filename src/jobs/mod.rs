//! Job layer: the rayon pool hand-off, permits, cancellation, the bounded job store.
