"""Simulator of the peel-front model of adhesive tape (k0-model and visco-elastic model)."""
