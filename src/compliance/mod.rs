//! EN 13201-2 / CIE 115 / RP-8 compliance (standards as data) and EN 13201-5 energy indicators.
