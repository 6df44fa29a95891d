"""Material ops."""
