"""The package version (one place; recorded in every cache entry)."""
__version__ = "0.1.0"
