"""Thin stage shells: each reads its keys of params.yaml, calls the library, writes outputs atomically."""
