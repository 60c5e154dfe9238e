"""momaslope.sim."""
