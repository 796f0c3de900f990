"""SQUID tunnel tasks: the Go2 inside procedural tunnel courses (terrain, curriculum, metrics, env)."""
