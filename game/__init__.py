"""The hand-offs between Cornershot's areas: what every area speaks, and nothing else.

``game`` is the bottom layer: vision, the planner, the simulator, the strategy and the agent
import it; it imports none of them. It holds the typed scene vision hands on (:mod:`game.scene`),
the representation's cell types (:mod:`game.cells`), the launch models of the two real games
(:mod:`game.launch`), the shot plan the strategy hands to the agent (:mod:`game.plan`) and the
world ↔ screen camera of Science Birds (:mod:`game.camera`).
"""
