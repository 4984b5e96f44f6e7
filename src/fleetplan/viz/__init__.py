"""Figures and animations of a plan (matplotlib, imported only when something is drawn)."""
