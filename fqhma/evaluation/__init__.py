"""Evaluation (Sec. IV): the subject-disjoint protocol, tracking accuracy, plots and the results report."""
