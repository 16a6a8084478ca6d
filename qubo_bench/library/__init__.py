"""Versioned instance libraries: specs (TOML), building, manifests, verification and best-known updates (docs/library.md)."""
