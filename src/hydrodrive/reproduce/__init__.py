"""Reproduction of the source paper's tables and figures (the report of `hydrodrive reproduce`)."""
