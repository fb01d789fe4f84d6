"""walking_control."""
