//! The evaluator: grids, observers, windows, quantities per point, metrics, TI, EIR.
