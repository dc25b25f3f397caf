"""Shared by every study: parameters and config errors, atomic file output, seeding, the stage CLI wrapper."""
