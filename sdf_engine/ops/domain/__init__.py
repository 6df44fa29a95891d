"""Domain ops."""
