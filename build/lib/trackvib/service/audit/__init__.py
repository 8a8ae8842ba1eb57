"""The audit trail of changes people made."""
