"""Vision: 840x480 (or any size) RGB screenshots to a :class:`game.scene.Scene`."""
