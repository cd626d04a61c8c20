"""Neural networks whose weights are states with their own differential equations."""
