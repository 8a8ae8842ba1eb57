"""Calibrations of a line to its measurements (issue 22): run on the job queue, read, applied
as a new line version. docs/calibration.md."""
