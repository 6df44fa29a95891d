"""Level of detail: the LOD operator of the seed paper."""
