"""Lines, their versions, geometry and sections."""
