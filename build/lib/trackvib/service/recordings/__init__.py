"""Geometry recordings of a line: upload, quality, profile and comparison."""
