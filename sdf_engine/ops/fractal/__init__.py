"""Fractals: iterated distance estimators."""
