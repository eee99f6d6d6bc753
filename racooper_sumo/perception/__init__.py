"""Perception: BEV features, confidence maps, feature selection and fusion (paper Sec. II)."""
