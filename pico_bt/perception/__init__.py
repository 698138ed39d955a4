"""Perception: laser scan -> points -> wall segments -> corner nodes and gaps.

The pipeline reads as its stages, each a pure function on numpy arrays:
``filter_ranges`` and ``drop_outliers`` (scan.py), ``split_and_merge``
(segments.py: split, total-least-squares fit, merge), ``find_nodes`` and
``find_gaps`` (features.py). ``extract_features`` (pipeline.py) runs them all.
"""
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.pipeline import extract_features, features_to_frame
from pico_bt.perception.types import Features, NodeKind

__all__ = ["PerceptionConfig", "extract_features", "features_to_frame", "Features", "NodeKind"]
