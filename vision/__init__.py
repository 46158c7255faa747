"""Vision: 840x480 (or any size) RGB screenshots to a :class:`vision.scene.Scene`."""
