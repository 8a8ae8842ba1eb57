"""The service's shared core: database, settings, errors, security, the queue, and the one seam to
the solver (solver_adapter)."""
