"""Writing bids out of the planner (no Qt)."""
