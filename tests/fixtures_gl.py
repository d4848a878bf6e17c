"""GL fixtures (owned by the renderer work)."""
