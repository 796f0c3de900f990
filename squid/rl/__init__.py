"""Reinforcement-learning runners of the project beyond rsl-rl's own (several PPO learners on one env)."""
