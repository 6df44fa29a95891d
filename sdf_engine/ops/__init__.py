"""The op library: one module per op, auto-discovered by `registry.all_ops()`."""
