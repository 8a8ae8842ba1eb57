"""Jobs: the one lifecycle (every status change) and the work of one job (run_job)."""
