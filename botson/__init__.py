"""Botson: runtime for a low-cost, LLM-powered social robot (see README.md)."""

__version__ = "0.1.0"
