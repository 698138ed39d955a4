"""Perception: laser scan -> points -> wall segments -> corner nodes and gaps.

The pipeline reads as its stages, each a pure function on numpy arrays:
``scan_to_points`` (filter ranges), ``split_and_merge`` (split, fit, merge),
``find_nodes`` and ``find_gaps`` (features). ``extract_features`` runs them all.
"""
