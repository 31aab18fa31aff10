"""Condensation tracking of the articulated 2-D skeleton (Sec. II-B): filter, likelihood, proposals, drawing."""
