"""trackvib simulation service: REST API, embedded job queue, storage, threshold checks."""
