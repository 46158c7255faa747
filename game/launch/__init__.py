"""The launch models of the real games: sling box → reference point, release point, flight, tap."""
