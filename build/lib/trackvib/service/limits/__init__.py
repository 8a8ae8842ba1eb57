"""Limit sets, threshold quantities and the checks of results against them."""
