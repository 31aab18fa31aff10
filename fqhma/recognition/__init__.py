"""Recognition (Sec. III): the qualitative normalised templates (eq. 15), the baselines, a user's own footage."""
