"""Input: datasets and their download, video decoding, foreground silhouettes, the synthetic data (Sec. III-A)."""
