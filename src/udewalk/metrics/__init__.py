"""Metrics computed from recorded arrays: balance outcomes, capture-point bounds, multibody ZMP."""

__all__: list[str] = []
