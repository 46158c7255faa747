"""Planning: zone representation, ballistics, the qualitative rebound search, shot choice."""
