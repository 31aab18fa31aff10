"""Thin DVC stage entry points: each reads its part of params.yaml and its inputs, calls the library, writes outputs."""
