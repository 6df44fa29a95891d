"""Primitives ops."""
