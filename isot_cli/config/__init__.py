"""Configuration files: pydantic models per file kind, loaded from YAML with line numbers kept for error messages."""
