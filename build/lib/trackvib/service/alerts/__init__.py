"""Alerts per section: raised from flagged checks, acknowledged and resolved."""
