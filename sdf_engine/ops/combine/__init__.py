"""Combine ops."""
