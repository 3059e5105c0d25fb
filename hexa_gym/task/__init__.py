"""What an episode is, with no engine: settings and their checks, actions, start states, reward, termination,
the observation layout, the info schema and the trajectories to track. Both engines call these functions."""
