"""Terrain: a DEM read and reprojected (dem.py), visibility per line (visibility.py), σz over it (evaluate.py)."""
