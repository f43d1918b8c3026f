"""The eyes: camera frames → faces, where to look, and what to tell (or show) the model."""
