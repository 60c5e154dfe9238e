"""Watching a run: the 3-D animation (one HTML file) and the URDF meshes it draws."""
