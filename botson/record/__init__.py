"""The record organ: every turn's events, durably, in SQLite."""
