"""Shared test helpers, one module a concern: waiting on threads, models, files, training
patterns, driving the browser."""
