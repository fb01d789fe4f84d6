"""sole_fem."""
