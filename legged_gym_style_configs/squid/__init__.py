"""Configs of the SQUID tunnel tasks and of the depth student distilled from their experts."""
