"""momaslope.control."""
