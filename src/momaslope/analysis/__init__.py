"""momaslope.analysis."""
