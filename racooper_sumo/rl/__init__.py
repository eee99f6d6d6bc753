"""Resource allocation: the allocators, one period's simulation and its evaluation, the RL
environment, and the hierarchical PPO agent with its learner and training."""
