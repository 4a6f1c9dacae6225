"""Benchmarks that run skyroute and its peers side by side on the same problems."""
