"""Measurements of a line (loaded deflection, axle-box acceleration) for calibration."""
