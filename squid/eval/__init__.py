"""Evaluation with the paper's protocol: metrics, intervals, trial layout, policy kinds and reports."""
