"""The world: owner of the true positions. It senses for the robots, applies their steps and
steers the leader's course; robots only ever see noisy readings in their own body frames."""
