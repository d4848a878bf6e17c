"""Server fixtures (owned by the service work)."""
