"""Fuzzy qualitative reasoning (Sec. II-C, II-D): fuzzy numbers, the FQ unit circle (eqs. 3-8), FQ kinematics (eqs. 9-14)."""
