"""Scenario validation, presets and defect types: what a job's scenario may contain."""
