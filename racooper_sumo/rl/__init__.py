"""Resource allocation: allocators, evaluation loop, and (later) the RL environment and agents."""
