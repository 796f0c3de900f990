"""Playing and looking at policies: ``play`` (the logic behind ``scripts/play.py``), rerun logging
(``rerun_logger``), geometry helpers, matplotlib frames."""
