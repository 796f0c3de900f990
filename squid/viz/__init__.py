"""Visualisation of playing policies: rerun logging (``rerun_logger``), geometry helpers, matplotlib frames."""
