//! Road schemes: cross-section strips, luminaire rows and arrangements, validated engine types.
