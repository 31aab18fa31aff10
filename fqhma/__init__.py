"""fqhma: Fuzzy Qualitative Human Motion Analysis (Chan & Liu, IEEE TFS 2009) as a reproducible pipeline."""

__version__ = "0.1.0"
