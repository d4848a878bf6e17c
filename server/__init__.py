"""shade-table's HTTP service: ``create_app()`` builds it, ``serve()`` runs it."""

__version__ = "0.1.0"
