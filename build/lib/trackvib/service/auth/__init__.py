"""Users, roles and API tokens: password hashes (argon2), token hashes, the store."""
