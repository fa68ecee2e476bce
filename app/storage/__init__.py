"""Mission persistence: the repository protocol and its SQLite implementation."""
