"""The world process: owner of the true positions. It senses for the robots, referees each
tick's commands (`referee`) and applies their steps (`node`); the model is `tether.model`."""
