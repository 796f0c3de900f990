"""The HP baseline's low-level posture controller task (``go2_posture``)."""
